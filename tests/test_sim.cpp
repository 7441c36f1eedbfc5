// Tests of the simulation library: trajectories, numerical differentiation, noise, the two plants
// and the bundled data sets.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/sim/dataset_generation.hpp"
#include "gpcomp/sim/pendulum.hpp"
#include "gpcomp/sim/planar2.hpp"
#include "gpcomp/sim/trajectory.hpp"
#include "gpcomp/table/csv.hpp"

namespace {

using namespace gpcomp::sim;
using Eigen::Vector2d;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << "cannot open " << path;
  std::ostringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

double parse_double(const std::string& text) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  EXPECT_TRUE(error == std::errc() && end == text.data() + text.size()) << "not a number: " << text;
  return value;
}

// The options of a "# gp-sim generate PLANT --recipe R --duration S --dt S --noise SD --seed N" line.
GenerationOptions parse_generation_comment(const std::string& line) {
  std::istringstream words(line);
  std::string hash, tool, subcommand, plant;
  words >> hash >> tool >> subcommand >> plant;
  EXPECT_EQ(hash, "#");
  EXPECT_EQ(tool, "gp-sim");
  EXPECT_EQ(subcommand, "generate");
  EXPECT_TRUE(plant == "pendulum" || plant == "planar2") << plant;
  GenerationOptions options =
      default_generation_options(plant == "planar2" ? SimulatedPlant::planar2 : SimulatedPlant::pendulum);
  for (std::string option, value; words >> option >> value;) {
    if (option == "--recipe") {
      EXPECT_TRUE(value == "consistent" || value == "notes") << value;
      options.recipe = value == "notes" ? LabelRecipe::notes : LabelRecipe::consistent;
    } else if (option == "--duration") {
      options.duration = parse_double(value);
    } else if (option == "--dt") {
      options.dt = parse_double(value);
    } else if (option == "--noise") {
      options.noise = parse_double(value);
    } else if (option == "--seed") {
      options.seed = std::stoull(value);
    } else if (option == "--record-every") {
      options.record_every = std::stoi(value);
    } else {
      ADD_FAILURE() << "unexpected option " << option;
    }
  }
  return options;
}

// ---------------------------------------------------------------- bundled data sets

class BundledDataset : public testing::TestWithParam<const char*> {};

// The data below the first line, from the options that line spells; that gp-sim writes that very
// line is cli.gp_sim's to check (it runs each file's first line and compares the bytes).
TEST_P(BundledDataset, IsReproducedByteForByteByTheCommandInItsFirstLine) {
  const std::string contents = read_file(std::string(GPCOMP_SOURCE_DIR "/datasets/") + GetParam());
  ASSERT_FALSE(contents.empty());
  const std::string first_line = contents.substr(0, contents.find('\n'));
  ASSERT_EQ(first_line.rfind("# ", 0), 0u);
  const GenerationOptions options = parse_generation_comment(first_line);
  const std::string regenerated = gpcomp::table::format_csv(generate_dataset(options), first_line.substr(2));
  EXPECT_EQ(regenerated.size(), contents.size());
  EXPECT_TRUE(regenerated == contents) << "datasets/" << GetParam() << " differs from the output of '"
                                       << first_line.substr(2) << "'; regenerate it with that command";
}

INSTANTIATE_TEST_SUITE_P(Sim, BundledDataset, testing::Values("pendulum.csv", "pendulum_clean.csv", "pendulum_notes.csv", "planar2.csv"));

TEST(BundledDatasets, UseTheDocumentedOptions) {
  const auto first_line = [](const char* name) {
    const std::string contents = read_file(std::string(GPCOMP_SOURCE_DIR "/datasets/") + name);
    return contents.substr(0, contents.find('\n'));
  };
  EXPECT_EQ(first_line("pendulum.csv"),
            "# gp-sim generate pendulum --recipe consistent --duration 5 --dt 0.01 --noise 0.02 --seed 1");
  EXPECT_EQ(first_line("pendulum_clean.csv"),
            "# gp-sim generate pendulum --recipe consistent --duration 5 --dt 0.01 --noise 0 --seed 1");
  EXPECT_EQ(first_line("pendulum_notes.csv"),
            "# gp-sim generate pendulum --recipe notes --duration 5 --dt 0.01 --noise 0 --seed 1");
  EXPECT_EQ(first_line("planar2.csv"),
            "# gp-sim generate planar2 --recipe consistent --duration 40 --dt 0.005 --noise 0.01 --seed 1 --record-every 4");
}

// ---------------------------------------------------------------- trajectories and differentiation

TEST(Gradient, MatchesNumpyOnAHandComputedArray) {
  // np.gradient([1, 2, 4, 7, 11], 0.5) = [2, 3, 5, 7, 8]
  const Eigen::VectorXd y = (Eigen::VectorXd(5) << 1.0, 2.0, 4.0, 7.0, 11.0).finished();
  const Eigen::VectorXd expected = (Eigen::VectorXd(5) << 2.0, 3.0, 5.0, 7.0, 8.0).finished();
  EXPECT_EQ(gradient(y, 0.5), expected);

  // Applied twice to squares: np.gradient(np.gradient([0, 1, 4, 9, 16, 25])) = [1, 1.5, 2, 2, 1.5, 1]
  const Eigen::VectorXd squares = (Eigen::VectorXd(6) << 0.0, 1.0, 4.0, 9.0, 16.0, 25.0).finished();
  const Eigen::VectorXd twice = (Eigen::VectorXd(6) << 1.0, 1.5, 2.0, 2.0, 1.5, 1.0).finished();
  EXPECT_EQ(gradient(gradient(squares, 1.0), 1.0), twice);

  // Two values: one-sided differences at both ends.
  EXPECT_EQ(gradient(Eigen::Vector2d(3.0, 5.0), 0.25), Eigen::VectorXd(Eigen::Vector2d(8.0, 8.0)));
}

TEST(SampleCount, RoundsTheRatioAndRejectsBadSteps) {
  EXPECT_EQ(sample_count(5.0, 0.01), 500u);
  EXPECT_EQ(sample_count(10.0, 0.005), 2000u);
  EXPECT_EQ(sample_count(0.3, 0.1), 3u);  // 0.3 / 0.1 = 2.9999999999999996
  EXPECT_THROW(sample_count(0.0, 0.01), gpcomp::Error);
  EXPECT_THROW(sample_count(-1.0, 0.01), gpcomp::Error);
  EXPECT_THROW(sample_count(5.0, 0.0), gpcomp::Error);
  EXPECT_THROW(sample_count(5.0, std::nan("")), gpcomp::Error);
  EXPECT_THROW(sample_count(std::numeric_limits<double>::infinity(), 0.01), gpcomp::Error);
  EXPECT_THROW(sample_count(0.01, 0.01), gpcomp::Error);  // one sample: nothing to differentiate
  EXPECT_THROW(sample_count(1e9, 1e-9), gpcomp::Error);
  try {
    sample_count(5.0, -0.01);
  } catch (const gpcomp::Error& e) {
    EXPECT_EQ(e.code(), gpcomp::ErrorCode::usage);
  }
}

TEST(MultiSine, DerivativesMatchCentralDifferences) {
  const MultiSineTrajectory excitation = planar2_excitation();
  const double h = 1e-5;
  for (double t : {0.0, 0.37, 2.5, 7.9}) {
    const Eigen::VectorXd velocity_fd = (excitation.position(t + h) - excitation.position(t - h)) / (2 * h);
    const Eigen::VectorXd acceleration_fd = (excitation.velocity(t + h) - excitation.velocity(t - h)) / (2 * h);
    EXPECT_LT((excitation.velocity(t) - velocity_fd).cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT((excitation.acceleration(t) - acceleration_fd).cwiseAbs().maxCoeff(), 1e-7);
  }
  const MultiSine pendulum = pendulum_excitation();
  EXPECT_DOUBLE_EQ(pendulum.position(0.3), 0.5 * std::sin(0.6));
  EXPECT_DOUBLE_EQ(pendulum.acceleration(0.3), -2.0 * std::sin(0.6));
}

// The schedule scales the sines around the offsets, with continuous derivatives across each ramp:
// central differences match inside and outside the ramps, and the scale holds between them.
TEST(MultiSine, AmplitudeScheduleKeepsTheDerivativesAnalytic) {
  MultiSineTrajectory scheduled = planar2_excitation();
  const MultiSineTrajectory plain = planar2_excitation();
  scheduled.schedule.starts = {0.0, 2.0, 4.0};
  scheduled.schedule.scales = {1.0, 1.5, 0.5};
  scheduled.schedule.ramp = 1.0;
  const double h = 1e-5;
  for (double t : {0.3, 1.99, 2.01, 2.25, 2.5, 2.99, 3.01, 3.5, 4.2, 4.99, 5.01, 6.3}) {
    const Eigen::VectorXd velocity_fd = (scheduled.position(t + h) - scheduled.position(t - h)) / (2 * h);
    const Eigen::VectorXd acceleration_fd = (scheduled.velocity(t + h) - scheduled.velocity(t - h)) / (2 * h);
    EXPECT_LT((scheduled.velocity(t) - velocity_fd).cwiseAbs().maxCoeff(), 1e-7) << "t = " << t;
    EXPECT_LT((scheduled.acceleration(t) - acceleration_fd).cwiseAbs().maxCoeff(), 1e-6) << "t = " << t;
  }
  // At a ramp's ends the jerk jumps (the difference is first order there), the acceleration does not.
  for (double t : {2.0, 3.0, 4.0, 5.0}) {
    EXPECT_LT((scheduled.acceleration(t + 1e-9) - scheduled.acceleration(t - 1e-9)).cwiseAbs().maxCoeff(), 1e-6) << "t = " << t;
    EXPECT_LT((scheduled.velocity(t + 1e-9) - scheduled.velocity(t - 1e-9)).cwiseAbs().maxCoeff(), 1e-7) << "t = " << t;
  }
  const Eigen::VectorXd offsets = (Eigen::VectorXd(2) << plain.joints[0].offset, plain.joints[1].offset).finished();
  for (double t : {0.5, 1.9}) EXPECT_EQ(scheduled.position(t), plain.position(t));
  for (double t : {3.2, 3.9}) {
    EXPECT_LT((scheduled.position(t) - offsets - 1.5 * (plain.position(t) - offsets)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((scheduled.acceleration(t) - 1.5 * plain.acceleration(t)).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_LT((scheduled.position(7.0) - offsets - 0.5 * (plain.position(7.0) - offsets)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(MultiSine, Planar2ExcitationStaysWithinOneRadianOfItsOffsets) {
  const MultiSineTrajectory excitation = planar2_excitation();
  ASSERT_EQ(excitation.joints.size(), 2u);
  for (double t = 0.0; t < 10.0; t += 0.01) {
    EXPECT_LE(std::abs(excitation.position(t)[0] - 0.3), 1.0);
    EXPECT_LE(std::abs(excitation.position(t)[1] - 0.6), 1.0);
  }
}

// ---------------------------------------------------------------- noise

TEST(GaussianNoise, IsReproducibleForASeedAndDiffersBetweenSeeds) {
  GaussianNoise a(1), b(1), c(2);
  std::vector<double> from_a, from_b, from_c;
  for (int i = 0; i < 1000; ++i) {
    from_a.push_back(a());
    from_b.push_back(b());
    from_c.push_back(c());
  }
  EXPECT_EQ(from_a, from_b);
  EXPECT_NE(from_a, from_c);

  // A data set: the same seed reproduces the labels, another seed changes them, and the inputs are
  // never perturbed.
  GenerationOptions options = default_generation_options(SimulatedPlant::planar2);
  options.duration = 1.0;
  options.noise = 0.01;
  const gpcomp::table::Table first = generate_dataset(options);
  const gpcomp::table::Table again = generate_dataset(options);
  options.seed = 2;
  const gpcomp::table::Table other_seed = generate_dataset(options);
  options.noise = 0.0;
  const gpcomp::table::Table clean = generate_dataset(options);
  EXPECT_EQ(first.values, again.values);
  EXPECT_NE(first.values.rightCols(2), other_seed.values.rightCols(2));
  EXPECT_EQ(first.values.leftCols(7), clean.values.leftCols(7));
  const Eigen::MatrixXd added = first.values.rightCols(2) - clean.values.rightCols(2);
  const double sd = std::sqrt(added.array().square().mean());
  EXPECT_NEAR(sd, 0.01, 0.001);
}

TEST(GaussianNoise, HasZeroMeanAndUnitVariance) {
  GaussianNoise noise(12345);
  const int n = 200000;
  double sum = 0.0, sum_squares = 0.0;
  for (int i = 0; i < n; ++i) {
    const double z = noise();
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum_squares += z * z;
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(sum_squares / n - mean * mean, 1.0, 0.015);
}

// ---------------------------------------------------------------- pendulum

TEST(Pendulum, ForwardAndInverseDynamicsAreInverses) {
  for (const PendulumModel& model : {true_pendulum(), nominal_pendulum()}) {
    for (double q : {-2.0, 0.0, 0.7}) {
      const double dq = 0.4 - q, ddq = 1.5 * q + 0.2;
      EXPECT_NEAR(model.forward_dynamics(q, dq, model.inverse_dynamics(q, dq, ddq)), ddq, 1e-12);
    }
  }
  const PendulumModel nominal = nominal_pendulum();
  // tau_nom(q, ddq) = m0 l0^2 ddq + m0 g l0 sin(q), independent of dq.
  EXPECT_DOUBLE_EQ(nominal.inverse_dynamics(0.3, 5.0, 2.0), 0.9 * 0.45 * 0.45 * 2.0 + 0.9 * 9.81 * 0.45 * std::sin(0.3));
}

TEST(Pendulum, ConsistentResidualIsTheUnmodelledTorque) {
  const gpcomp::table::Table table = generate_dataset(default_generation_options(SimulatedPlant::pendulum));
  ASSERT_EQ(table.values.rows(), 500);
  ASSERT_EQ(table.column_names, (std::vector<std::string>{"t", "q_1", "dq_1", "ddq_1", "residual_1"}));
  const PendulumModel plant = true_pendulum(), nominal = nominal_pendulum();
  const double inertia_gap = plant.inertia() - nominal.inertia();
  const double gravity_gap = (1.0 * 0.5 - 0.9 * 0.45) * 9.81;
  for (Eigen::Index k = 0; k < table.values.rows(); ++k) {
    const double q = table.values(k, 1), dq = table.values(k, 2), ddq = table.values(k, 3);
    // d = (I - I0) ddq + b dq + (m l - m0 l0) g sin q
    EXPECT_NEAR(table.values(k, 4), inertia_gap * ddq + 0.2 * dq + gravity_gap * std::sin(q), 1e-12) << "row " << k;
    EXPECT_NEAR(table.values(k, 4), pendulum_unmodelled_torque(plant, nominal, q, dq, ddq), 1e-12);
  }
  EXPECT_DOUBLE_EQ(table.values(499, 0), 4.99);
}

TEST(Pendulum, NotesRecipeRecordsThePostStepStateAndTheDesiredAcceleration) {
  GenerationOptions options = default_generation_options(SimulatedPlant::pendulum);
  const gpcomp::table::Table consistent = generate_dataset(options);
  options.recipe = LabelRecipe::notes;
  const gpcomp::table::Table notes = generate_dataset(options);
  ASSERT_EQ(notes.column_names, (std::vector<std::string>{"t", "q_1", "dq_1", "ddq_des_1", "residual_1"}));
  const Eigen::Index n = consistent.values.rows();
  // Row k of the notes recipe holds the state that row k + 1 of the consistent recipe starts from.
  EXPECT_EQ(notes.values.block(0, 1, n - 1, 2), consistent.values.block(1, 1, n - 1, 2));
  EXPECT_EQ(notes.values.col(0), consistent.values.col(0));

  // The desired acceleration is np.gradient applied twice to 0.5 sin(2 t).
  Eigen::VectorXd q_des(n);
  for (Eigen::Index k = 0; k < n; ++k) q_des[k] = 0.5 * std::sin(2.0 * static_cast<double>(k) * 0.01);
  EXPECT_EQ(notes.values.col(3), gradient(gradient(q_des, 0.01), 0.01));

  // The label is not the unmodelled torque at the recorded inputs: that is the recipe's flaw.
  const PendulumModel plant = true_pendulum(), nominal = nominal_pendulum();
  double worst = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double at_inputs = pendulum_unmodelled_torque(plant, nominal, notes.values(k, 1), notes.values(k, 2), notes.values(k, 3));
    worst = std::max(worst, std::abs(notes.values(k, 4) - at_inputs));
  }
  EXPECT_GT(worst, 0.01);
}

// ---------------------------------------------------------------- planar2

// Positions and velocities of the two centres of mass and the payload, from the arm's geometry
// alone; the Lagrangian below uses them, not mass_matrix() or gravity_torque().
struct PointKinematics {
  Vector2d com1, com2, tip;
  Vector2d com1_velocity, com2_velocity, tip_velocity;
};

PointKinematics point_kinematics(const Planar2Model& arm, const Vector2d& q, const Vector2d& dq) {
  const Vector2d u1(std::cos(q[0]), std::sin(q[0])), u12(std::cos(q[0] + q[1]), std::sin(q[0] + q[1]));
  const Vector2d n1(-u1[1], u1[0]), n12(-u12[1], u12[0]);  // d u / d angle
  const double w1 = dq[0], w12 = dq[0] + dq[1];
  PointKinematics k;
  k.com1 = arm.com_distance[0] * u1;
  k.com2 = arm.link_length[0] * u1 + arm.com_distance[1] * u12;
  k.tip = arm.link_length[0] * u1 + arm.link_length[1] * u12;
  k.com1_velocity = arm.com_distance[0] * w1 * n1;
  k.com2_velocity = arm.link_length[0] * w1 * n1 + arm.com_distance[1] * w12 * n12;
  k.tip_velocity = arm.link_length[0] * w1 * n1 + arm.link_length[1] * w12 * n12;
  return k;
}

double kinetic_energy_from_kinematics(const Planar2Model& arm, const Vector2d& q, const Vector2d& dq) {
  const PointKinematics k = point_kinematics(arm, q, dq);
  return 0.5 * arm.link_mass[0] * k.com1_velocity.squaredNorm() + 0.5 * arm.link_inertia[0] * dq[0] * dq[0] +
         0.5 * arm.link_mass[1] * k.com2_velocity.squaredNorm() +
         0.5 * arm.link_inertia[1] * (dq[0] + dq[1]) * (dq[0] + dq[1]) +
         0.5 * arm.payload_mass * k.tip_velocity.squaredNorm();
}

double potential_energy_from_kinematics(const Planar2Model& arm, const Vector2d& q) {
  const PointKinematics k = point_kinematics(arm, q, Vector2d::Zero());
  return arm.gravity * (arm.link_mass[0] * k.com1[1] + arm.link_mass[1] * k.com2[1] + arm.payload_mass * k.tip[1]);
}

double lagrangian(const Planar2Model& arm, const Vector2d& q, const Vector2d& dq) {
  return kinetic_energy_from_kinematics(arm, q, dq) - potential_energy_from_kinematics(arm, q);
}

// dL/d(dq) by central differences; exact up to rounding, since L is quadratic in dq.
Vector2d generalised_momentum(const Planar2Model& arm, const Vector2d& q, const Vector2d& dq) {
  const double h = 1e-3;
  Vector2d p;
  for (int i = 0; i < 2; ++i) {
    const Vector2d e = h * Vector2d::Unit(i);
    p[i] = (lagrangian(arm, q, dq + e) - lagrangian(arm, q, dq - e)) / (2 * h);
  }
  return p;
}

// tau = d/dt dL/d(dq) - dL/dq, the time derivative taken along q(s) = q + s dq + s^2 ddq / 2.
Vector2d euler_lagrange_torque(const Planar2Model& arm, const Vector2d& q, const Vector2d& dq, const Vector2d& ddq) {
  const double s = 1e-4;
  const Vector2d momentum_rate = (generalised_momentum(arm, q + s * dq + 0.5 * s * s * ddq, dq + s * ddq) -
                                  generalised_momentum(arm, q - s * dq + 0.5 * s * s * ddq, dq - s * ddq)) /
                                 (2 * s);
  const double h = 1e-6;
  Vector2d dl_dq;
  for (int i = 0; i < 2; ++i) {
    const Vector2d e = h * Vector2d::Unit(i);
    dl_dq[i] = (lagrangian(arm, q + e, dq) - lagrangian(arm, q - e, dq)) / (2 * h);
  }
  return momentum_rate - dl_dq;
}

Planar2Model frictionless(Planar2Model arm) {
  arm.viscous_friction.setZero();
  arm.coulomb_friction.setZero();
  return arm;
}

const std::vector<Vector2d>& sample_angles() {
  static const std::vector<Vector2d> angles{Vector2d(0.0, 0.0),   Vector2d(0.3, 0.6),  Vector2d(-1.2, 2.5),
                                            Vector2d(2.0, -3.0),  Vector2d(0.7, 3.1),  Vector2d(-2.9, -0.4)};
  return angles;
}

TEST(Planar2, MassMatrixIsSymmetricPositiveDefinite) {
  for (const Planar2Model& arm : {true_planar2(), nominal_planar2()}) {
    for (double q2 = -M_PI; q2 <= M_PI; q2 += 0.05) {
      const Eigen::Matrix2d m = arm.mass_matrix(Vector2d(0.4, q2));
      EXPECT_EQ(m(0, 1), m(1, 0));
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(m);
      EXPECT_GT(eigen.eigenvalues().minCoeff(), 1e-3) << "q2 = " << q2;
    }
  }
}

TEST(Planar2, KineticAndPotentialEnergyMatchThePointKinematics) {
  // 1/2 dq' M dq equals the kinetic energy summed over the links and the payload, for any dq: this
  // checks every entry of M(q) against the geometry.
  for (const Planar2Model& arm : {true_planar2(), nominal_planar2()}) {
    for (const Vector2d& q : sample_angles()) {
      for (const Vector2d& dq : {Vector2d(1.0, 0.0), Vector2d(0.0, 1.0), Vector2d(0.8, -1.7)}) {
        EXPECT_NEAR(arm.kinetic_energy(q, dq), kinetic_energy_from_kinematics(arm, q, dq), 1e-12);
      }
      EXPECT_NEAR(arm.potential_energy(q), potential_energy_from_kinematics(arm, q), 1e-12);
    }
  }
}

TEST(Planar2, InverseDynamicsMatchesTheEulerLagrangeEquations) {
  for (const Planar2Model& arm : {frictionless(true_planar2()), nominal_planar2()}) {
    for (const Vector2d& q : sample_angles()) {
      const Vector2d dq(1.3 - q[1], 0.5 + 0.4 * q[0]);
      const Vector2d ddq(-2.0 + q[0], 3.0 * std::sin(q[1]));
      const Vector2d expected = euler_lagrange_torque(arm, q, dq, ddq);
      const Vector2d actual = arm.inverse_dynamics(q, dq, ddq);
      EXPECT_LT((actual - expected).cwiseAbs().maxCoeff(), 1e-6) << "q = " << q.transpose() << ": " << actual.transpose()
                                                                 << " vs " << expected.transpose();
    }
  }
}

TEST(Planar2, FrictionlessArmConservesEnergyWithoutTorque) {
  const Planar2Model arm = frictionless(true_planar2());
  // Semi-implicit Euler is symplectic: the energy error stays bounded and shrinks like O(h). A wrong
  // term in the forward dynamics would instead leave an error that does not shrink with h.
  const auto worst_energy_error = [&](double h) {
    Vector2d q(0.3, 0.6), dq(0.5, -1.0);
    const auto energy = [&] { return arm.kinetic_energy(q, dq) + arm.potential_energy(q); };
    const double initial = energy();
    double worst = 0.0;
    const int steps = static_cast<int>(std::lround(1.0 / h));  // 1 s
    for (int i = 0; i < steps; ++i) {
      dq += arm.forward_dynamics(q, dq, Vector2d::Zero()) * h;
      q += dq * h;
      worst = std::max(worst, std::abs(energy() - initial));
    }
    return worst;
  };
  const double coarse = worst_energy_error(2e-5), fine = worst_energy_error(1e-5);
  EXPECT_LT(fine, 1e-2);
  EXPECT_NEAR(coarse / fine, 2.0, 0.2) << coarse << " J at h = 2e-5, " << fine << " J at h = 1e-5";
}

TEST(Planar2, ForwardAndInverseDynamicsAreInverses) {
  const Planar2Model arm = true_planar2();
  for (const Vector2d& q : sample_angles()) {
    const Vector2d dq(0.2 * q[0] - 0.1, 0.005);  // inside the smooth Coulomb band too
    const Vector2d ddq(1.0, -2.0);
    EXPECT_LT((arm.forward_dynamics(q, dq, arm.inverse_dynamics(q, dq, ddq)) - ddq).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Planar2, FrictionIsViscousPlusSmoothCoulomb) {
  const Planar2Model arm = true_planar2();
  const Vector2d dq(0.5, -0.003);
  const Vector2d f = arm.friction_torque(dq);
  EXPECT_DOUBLE_EQ(f[0], 0.3 * 0.5 + 0.5 * std::tanh(0.5 / 0.01));
  EXPECT_DOUBLE_EQ(f[1], 0.2 * -0.003 + 0.3 * std::tanh(-0.003 / 0.01));
  EXPECT_EQ(nominal_planar2().friction_torque(dq), Vector2d::Zero());
}

TEST(Planar2, SubstepsKeepTheIntegrationStepAtMostHalfAMillisecond) {
  EXPECT_EQ(planar2_substep_count(0.005), 10);
  EXPECT_EQ(planar2_substep_count(0.0005), 1);
  EXPECT_EQ(planar2_substep_count(0.0001), 1);
  EXPECT_EQ(planar2_substep_count(0.0051), 11);
}

TEST(Planar2, ConsistentResidualIsTheUnmodelledTorque) {
  const gpcomp::table::Table table = generate_dataset(default_generation_options(SimulatedPlant::planar2));
  ASSERT_EQ(table.values.rows(), 2000);
  ASSERT_EQ(table.column_names, (std::vector<std::string>{"t", "q_1", "q_2", "dq_1", "dq_2", "ddq_1", "ddq_2",
                                                          "residual_1", "residual_2"}));
  const Planar2Model plant = true_planar2(), nominal = nominal_planar2();
  double tracking_error = 0.0;
  const MultiSineTrajectory excitation = planar2_excitation();
  for (Eigen::Index k = 0; k < table.values.rows(); ++k) {
    const Vector2d q = table.values.row(k).segment<2>(1).transpose();
    const Vector2d dq = table.values.row(k).segment<2>(3).transpose();
    const Vector2d ddq = table.values.row(k).segment<2>(5).transpose();
    const Vector2d residual = table.values.row(k).segment<2>(7).transpose();
    // (M - M0) ddq + (C - C0) dq + (g - g0) + f
    const Vector2d unmodelled = (plant.mass_matrix(q) - nominal.mass_matrix(q)) * ddq +
                                plant.coriolis_centrifugal(q, dq) - nominal.coriolis_centrifugal(q, dq) +
                                plant.gravity_torque(q) - nominal.gravity_torque(q) + plant.friction_torque(dq);
    EXPECT_LT((residual - unmodelled).cwiseAbs().maxCoeff(), 1e-12) << "row " << k;
    tracking_error = std::max(tracking_error, (q - excitation.position(table.values(k, 0))).cwiseAbs().maxCoeff());
  }
  // Computed torque on the wrong model still tracks, but loosely: joint 2's unmodelled payload and
  // link-mass torque (about 1.5 N m) over its nominal inertia (about 0.08 kg m^2) and kp = 100
  // alone give an offset near 0.2 rad, and friction adds to it.
  EXPECT_LT(tracking_error, 0.5);
  EXPECT_GT(tracking_error, 0.05);
}

// ---------------------------------------------------------------- options and formatting

TEST(DatasetGeneration, RejectsBadOptionsWithAUsageError) {
  GenerationOptions options = default_generation_options(SimulatedPlant::planar2);
  options.noise = -0.1;
  EXPECT_THROW(generate_dataset(options), gpcomp::Error);
  options.noise = std::numeric_limits<double>::infinity();
  EXPECT_THROW(generate_dataset(options), gpcomp::Error);
  options.noise = 0.0;
  options.dt = -0.005;
  try {
    generate_dataset(options);
    ADD_FAILURE() << "no error for a negative dt";
  } catch (const gpcomp::Error& e) {
    EXPECT_EQ(e.code(), gpcomp::ErrorCode::usage);
  }
}

TEST(DatasetGeneration, CsvNumbersReadBackExactly) {
  GenerationOptions options = default_generation_options(SimulatedPlant::planar2);
  options.duration = 0.05;
  options.noise = 0.01;
  const gpcomp::table::Table table = generate_dataset(options);
  const std::string csv = gpcomp::table::format_csv(table, "a comment");
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "# a comment");
  std::getline(lines, line);
  EXPECT_EQ(line, "t,q_1,q_2,dq_1,dq_2,ddq_1,ddq_2,residual_1,residual_2");
  for (Eigen::Index k = 0; std::getline(lines, line); ++k) {
    ASSERT_LT(k, table.values.rows());
    std::istringstream cells(line);
    std::string cell;
    for (Eigen::Index j = 0; std::getline(cells, cell, ','); ++j) {
      EXPECT_EQ(parse_double(cell), table.values(k, j)) << cell;
    }
  }
  EXPECT_EQ(gpcomp::table::format_csv(table, "").substr(0, 2), "t,");
}

}  // namespace

namespace {

TEST(DatasetGeneration, RecordEveryKeepsEveryNthControlStep) {
  GenerationOptions options = default_generation_options(SimulatedPlant::planar2);
  options.duration = 0.5;  // 100 control steps
  options.record_every = 1;
  const gpcomp::table::Table all = generate_dataset(options);
  options.record_every = 4;
  const gpcomp::table::Table some = generate_dataset(options);
  ASSERT_EQ(all.values.rows(), 100);
  ASSERT_EQ(some.values.rows(), 25);
  for (Eigen::Index r = 0; r < some.values.rows(); ++r) EXPECT_EQ(some.values.row(r), all.values.row(4 * r));
  options.plant = SimulatedPlant::pendulum;
  EXPECT_THROW(generate_dataset(options), gpcomp::Error);
}

}  // namespace
