// The rbd basis: the base-parameter reduction on a chain whose unidentifiable parameters are
// known, the input and output mapping, the general Gaussian prior of beta (information form)
// against the dense Gaussian, the fit with beta shared across outputs against the dense joint
// posterior of all outputs stacked, the predictor against the formula, the model file round trip,
// and recovery of a physical residual far outside the training states.
#include "gpcomp/train/rigid_body_basis.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <set>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/cross_kernel.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/online_retraining.hpp"
#include "gpcomp/train/thinning.hpp"
#include "test_support.hpp"

namespace gpcomp::train {
using runtime::BasisFamily;
using runtime::Kernel;
using runtime::Model;
using runtime::ModelLoadOptions;
using runtime::ModelMethod;
using runtime::OutputModel;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::RigidBodyBasis;
using runtime::RigidBodyChain;
using runtime::RigidBodyRegressor;
using runtime::load_model;
using runtime::method_name;
using runtime::model_from_json;
using runtime::model_to_json;
using runtime::save_model;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using test_support::contains;
using test_support::error_message;

RigidBodyChain planar2_chain() {
  std::string path = GPCOMP_TEST_DATA_DIR;
  path.append("/planar2_nominal.urdf");
  return dynamics::UrdfChainModel::from_file(path)->rigid_body_chain();
}

// The deprecated spelling on purpose (q1 for q_1): the rbd plan finds inputs as table::find_column
// does, under either.
const std::vector<std::string> kInputs = {"q1", "q2", "dq1", "dq2", "ddq1", "ddq2"};
// The Coulomb velocity of the physical residual's friction, per joint.
const double kCoulombVelocity[2] = {0.01, 0.01};

// Random states of the planar arm in a box, as a model's raw inputs.
MatrixXd random_states(Index rows, double scale, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MatrixXd x(rows, 6);
  for (Index i = 0; i < rows; ++i) {
    for (Index k = 0; k < 6; ++k) x(i, k) = scale * (k < 2 ? 1.5 : k < 4 ? 1.0 : 3.0) * u(rng);
  }
  return x;
}

// A physical residual: what a heavier, offset second link and friction add, Y(x) dpi + friction.
VectorXd physical_residual(const RigidBodyChain& chain, const MatrixXd& x, Index joint,
                           const double* coulomb_velocity = kCoulombVelocity) {
  RigidBodyRegressor regressor(chain);
  VectorXd dpi = VectorXd::Zero(regressor.matrix().cols());
  dpi[10] = 0.4;                  // m of link 2
  dpi[11] = 0.4 * 0.4;            // its m c_x: 0.4 kg at the tip
  dpi[17] = 0.4 * 0.4 * 0.4;      // and its I_yy about the joint
  dpi[13] = 0.05;                 // m c_z of link 2: a centre of mass off the link's axis
  dpi[7] = 0.02;                  // I_yy of link 1
  dpi[20] = 0.3, dpi[21] = 0.5;   // viscous and Coulomb friction of joint 1
  dpi[22] = 0.2, dpi[23] = 0.3;   // and of joint 2
  VectorXd tau(x.rows());
  for (Index i = 0; i < x.rows(); ++i) {
    const Eigen::Vector2d q = x.row(i).segment<2>(0), dq = x.row(i).segment<2>(2), ddq = x.row(i).segment<2>(4);
    regressor.evaluate(q.data(), dq.data(), ddq.data(), coulomb_velocity);
    tau[i] = regressor.matrix().row(joint).dot(dpi);
  }
  return tau;
}

TEST(RigidBodyBasis, ThePlanarArmKeepsItsSixBaseInertialParametersAndTheFriction) {
  // A planar 2R arm turning about y, gravity in its plane: the inertial parameters that move it
  // are m c_x, m c_z and I_yy of each link (a mass and its first moment along y, and the other
  // inertias, do nothing or only in combination); with both joints' rows stacked all six are
  // identifiable (six base parameters), and so are the four friction coefficients.
  const MatrixXd x = random_states(300, 1.0, 3);
  RigidBodyBasisOptions options;
  options.chain = planar2_chain();
  const RigidBodyBasisPlan plan = plan_rigid_body_basis(options, kInputs, {"residual1", "residual2"}, x, 1);
  // Which of link 1's combinations stands for a group (m c_x of link 1, or the mass of link 2,
  // which acts through link 1's length) is the pivoting's choice; the count and link 2's are not.
  const std::set<std::string> kept(plan.column_names.begin(), plan.column_names.end());
  ASSERT_EQ(kept.size(), 12u);
  for (const char* name : {"mcx_joint2", "mcz_joint2", "Iyy_joint2", "Iyy_joint1", "mcz_joint1", "fv_joint1", "fc_joint1",
                           "fv_joint2", "fc_joint2", "tau0_joint1", "tau0_joint2"}) {
    EXPECT_EQ(kept.count(name), 1u) << name;
  }
  EXPECT_TRUE(kept.count("mcx_joint1") + kept.count("m_joint2") == 1);
  for (const std::string& name : kept) {  // nothing that acts out of the plane
    for (const char* idle : {"mcy", "Ixx", "Ixy", "Ixz", "Iyz", "Izz"}) EXPECT_FALSE(contains(name, idle)) << name;
  }
  EXPECT_EQ(plan.output_joint, (std::vector<Index>{0, 1}));
  // Joint 2's row does not see link 1 or joint 1's friction.
  for (Index c : plan.output_columns[1]) EXPECT_TRUE(contains(plan.column_names[static_cast<std::size_t>(c)], "joint2"));
  EXPECT_EQ(plan.output_columns[0].size(), 9u);
  EXPECT_EQ(plan.output_columns[1].size(), 6u);
  EXPECT_EQ(plan.basis.coulomb_velocity, VectorXd::Constant(2, options.coulomb_velocity));

  // Every dropped column is a combination of the kept ones, on states the reduction never saw.
  RigidBodyRegressor regressor(options.chain);
  const MatrixXd fresh = random_states(200, 1.3, 99);
  MatrixXd stacked(2 * fresh.rows(), regressor.matrix().cols());
  for (Index i = 0; i < fresh.rows(); ++i) {
    const Eigen::Vector2d q = fresh.row(i).segment<2>(0), dq = fresh.row(i).segment<2>(2), ddq = fresh.row(i).segment<2>(4);
    regressor.evaluate(q.data(), dq.data(), ddq.data(), kCoulombVelocity);
    stacked.row(2 * i) = regressor.matrix().row(0);
    stacked.row(2 * i + 1) = regressor.matrix().row(1);
  }
  MatrixXd basis(stacked.rows(), static_cast<Index>(plan.basis.columns.size()));
  for (std::size_t k = 0; k < plan.basis.columns.size(); ++k) basis.col(static_cast<Index>(k)) = stacked.col(plan.basis.columns[k]);
  const Eigen::ColPivHouseholderQR<MatrixXd> qr(basis);
  EXPECT_EQ(qr.rank(), basis.cols());
  for (Index c = 0; c < stacked.cols(); ++c) {
    const VectorXd residual = stacked.col(c) - basis * qr.solve(stacked.col(c));
    EXPECT_LT(residual.norm(), 1e-9 * std::max(1.0, stacked.col(c).norm())) << "column " << c;
  }

  // One beta per output: each output's own row decides its columns.
  options.share = RigidBodyBasisOptions::Share::none;
  const RigidBodyBasisPlan own = plan_rigid_body_basis(options, kInputs, {"residual1", "residual2"}, x, 1);
  EXPECT_EQ(own.output_columns[1].size(), 6u);
  EXPECT_GE(own.output_columns[0].size(), 9u);

  // Without the offsets, the same columns but those.
  options.share = RigidBodyBasisOptions::Share::outputs;
  options.torque_offset = RigidBodyBasisOptions::TorqueOffset::none;
  const RigidBodyBasisPlan plain = plan_rigid_body_basis(options, kInputs, {"residual1", "residual2"}, x, 1);
  std::set<std::string> without(kept);
  without.erase("tau0_joint1");
  without.erase("tau0_joint2");
  EXPECT_EQ(std::set<std::string>(plain.column_names.begin(), plain.column_names.end()), without);
}

TEST(RigidBodyBasis, InputsAndOutputsMapByNameByPositionOrExplicitly) {
  const MatrixXd x = random_states(50, 1.0, 4);
  RigidBodyBasisOptions options;
  options.chain = planar2_chain();
  // gp-residual's names, in another order.
  const std::vector<std::string> named = {"dq_joint1", "q_joint2", "q_joint1", "ddq_joint2", "dq_joint2", "ddq_joint1"};
  const RigidBodyBasisPlan by_name = plan_rigid_body_basis(options, named, {"residual_joint2"}, x, 1);
  EXPECT_EQ(by_name.basis.q_inputs, (std::vector<Index>{2, 1}));
  EXPECT_EQ(by_name.basis.dq_inputs, (std::vector<Index>{0, 4}));
  EXPECT_EQ(by_name.basis.ddq_inputs, (std::vector<Index>{5, 3}));
  EXPECT_EQ(by_name.output_joint, (std::vector<Index>{1}));
  // A subset of the joints by positional name, and an unnamed output by its position.
  EXPECT_EQ(plan_rigid_body_basis(options, kInputs, {"residual2"}, x, 1).output_joint, (std::vector<Index>{1}));
  EXPECT_EQ(plan_rigid_body_basis(options, kInputs, {"tau_a", "tau_b"}, x, 1).output_joint, (std::vector<Index>{0, 1}));
  // Explicit columns.
  options.inputs = {{"a", "b"}, {"c", "d"}, {"e", "f"}};
  EXPECT_EQ(plan_rigid_body_basis(options, {"f", "e", "d", "c", "b", "a"}, {"y"}, x, 1).basis.q_inputs,
            (std::vector<Index>{5, 4}));

  // Mismatches name the chain's joints and the model's columns.
  options.inputs = {};
  const std::string missing = error_message(
      [&] { plan_rigid_body_basis(options, {"q1", "q2", "dq1", "dq2", "acc1", "acc2"}, {"residual1"}, x, 1); }, ErrorCode::usage);
  EXPECT_TRUE(contains(missing, "no input ddq_joint1 or ddq_1 for joint 'joint1'"));
  EXPECT_TRUE(contains(missing, "joint1, joint2"));
  EXPECT_TRUE(contains(missing, "acc1, acc2"));
  EXPECT_TRUE(contains(error_message([&] { plan_rigid_body_basis(options, kInputs, {"y1", "y2", "y3"}, x, 1); }, ErrorCode::usage),
                       "past the chain's 2 joints"));
  EXPECT_TRUE(contains(error_message([&] { plan_rigid_body_basis(options, kInputs, {"residual2", "residual_joint2"}, x, 1); },
                                     ErrorCode::usage),
                       "both model joint 'joint2'"));
  options.inputs = {{"q1"}, {"dq1", "dq2"}, {"ddq1", "ddq2"}};
  EXPECT_TRUE(contains(error_message([&] { plan_rigid_body_basis(options, kInputs, {"y"}, x, 1); }, ErrorCode::usage),
                       "1 q inputs given for a chain of 2 joints"));
}

// log N(y; H m0, K + H S0 H^T) and beta's posterior mean, densely.
double dense_log_likelihood(const MatrixXd& covariance, const VectorXd& residual) {
  const Eigen::LLT<MatrixXd> llt(covariance);
  return -0.5 * residual.dot(llt.solve(residual)) - llt.matrixLLT().diagonal().array().log().sum() -
         0.5 * static_cast<double>(residual.size()) * std::log(2.0 * std::numbers::pi);
}

MatrixXd kernel_matrix_of(const Kernel& kernel, const VectorXd& theta, const MatrixXd& a, const MatrixXd& b) {
  CrossKernelWorkspace workspace;
  return compute_cross_kernel(kernel, theta.head(kernel.parameter_count()), a, b, workspace);
}

// Random inputs z (2 columns), basis columns h (3) and targets y, an SE-ARD kernel and its theta.
struct SmallProblem {
  MatrixXd z, h;
  VectorXd y, theta;
  Kernel kernel = Kernel::parse("se_ard", 2);
};
SmallProblem small_problem(Index rows, unsigned seed, const VectorXd& theta) {
  return {test_support::random_normal(rows, 2, seed), test_support::random_normal(rows, 3, seed + 1),
          test_support::random_normal(rows, 1, seed + 2).col(0), theta};
}

TEST(RigidBodyBasis, AGeneralGaussianPriorOfBetaMatchesTheDenseGaussian) {
  const SmallProblem p = small_problem(40, 5, (VectorXd(4) << 0.2, -0.3, 0.1, std::log(0.05)).finished());
  const MatrixXd &z = p.z, &h = p.h;
  const VectorXd &y = p.y, &theta = p.theta;
  const Kernel& kernel = p.kernel;
  // A prior with a mean and correlations, in information form.
  MatrixXd s0(3, 3);
  s0 << 2.0, 0.3, -0.2, 0.3, 1.0, 0.1, -0.2, 0.1, 0.5;
  const VectorXd m0 = (VectorXd(3) << 0.5, -1.0, 0.25).finished();
  BasisPrior prior;
  prior.kind = BasisPrior::Kind::information;
  prior.precision = s0.inverse();
  prior.information = prior.precision * m0;
  ExactGpOptions options;
  options.threads = 1;
  options.basis_prior = prior;
  ExactGp gp(kernel, z, y, options, h);
  const LmlEvaluation e = gp.log_marginal_likelihood(theta, true);
  ASSERT_TRUE(e.ok) << e.failure;
  const auto dense = [&](const VectorXd& t) {
    MatrixXd k = kernel_matrix_of(kernel, t, z, z);
    k.diagonal().array() += std::exp(t[3]);
    return dense_log_likelihood(k + h * s0 * h.transpose(), y - h * m0);
  };
  EXPECT_NEAR(e.value, dense(theta), 1e-9 * std::abs(e.value));
  for (Index j = 0; j < theta.size(); ++j) {
    VectorXd up = theta, down = theta;
    up[j] += 1e-5;
    down[j] -= 1e-5;
    EXPECT_NEAR(e.gradient[j], (dense(up) - dense(down)) / 2e-5, 1e-6 * std::max(1.0, std::abs(e.gradient[j]))) << j;
  }
  // beta | y ~ N(A^-1 (S0^-1 m0 + H^T Ky^-1 y), A^-1), A = S0^-1 + H^T Ky^-1 H.
  MatrixXd ky = kernel_matrix_of(kernel, theta, z, z);
  ky.diagonal().array() += std::exp(theta[3]);
  const MatrixXd a = s0.inverse() + h.transpose() * ky.llt().solve(h);
  const VectorXd mean = a.llt().solve(s0.inverse() * m0 + h.transpose() * ky.llt().solve(y));
  const ExactPosterior post = gp.posterior(theta);
  EXPECT_LT((post.basis.mean - mean).norm(), 1e-9 * mean.norm());
  EXPECT_LT((post.basis.covariance - a.inverse()).norm(), 1e-9 * a.inverse().norm());
}

Dataset physical_dataset(Index rows, double scale, unsigned seed, double noise,
                         const double* coulomb_velocity = kCoulombVelocity, const Eigen::Vector2d& offset = Eigen::Vector2d::Zero()) {
  const RigidBodyChain chain = planar2_chain();
  const MatrixXd x = random_states(rows, scale, seed);
  const MatrixXd e = test_support::random_normal(rows, 2, seed + 1);
  MatrixXd y(rows, 2);
  for (Index j = 0; j < 2; ++j) {
    // Besides the physics, a smooth effect no rigid body has, for the GP.
    y.col(j) = physical_residual(chain, x, j, coulomb_velocity) + Eigen::VectorXd::Constant(rows, offset[j]) + 0.05 * (x.col(0).array() * (1.0 + Eigen::ArrayXd::Constant(rows, j))).sin().matrix() +
               noise * e.col(j);
  }
  return make_dataset(x, y, kInputs, {"residual1", "residual2"});
}

FitOptions rbd_options(RigidBodyBasisOptions::Share share) {
  FitOptions options;
  options.kernel = "se_ard";
  options.basis = BasisFamily::rbd;
  options.rigid_body.chain = planar2_chain();
  options.rigid_body.share = share;
  options.threads = 1;
  return options;
}

TEST(RigidBodyBasis, TheSharedFitHoldsTheJointPosteriorOfAllOutputsStacked) {
  const Dataset data = physical_dataset(80, 1.0, 11, 0.01);
  const FitResult fit = fit_gp(data, rbd_options(RigidBodyBasisOptions::Share::outputs));
  const Model& model = fit.model;
  ASSERT_EQ(model.basis, BasisFamily::rbd);
  const auto p = static_cast<Index>(model.basis_names.size());
  const Index n = data.rows();
  const Kernel kernel = Kernel::parse("se_ard", 6);
  // y = H beta + f + noise for both outputs stacked: covariance blockdiag(Ky_o) + H B H^T.
  MatrixXd h = MatrixXd::Zero(2 * n, p);
  MatrixXd covariance = MatrixXd::Zero(2 * n, 2 * n);
  VectorXd y(2 * n);
  RigidBodyRegressor regressor(model.rigid_body.chain);
  for (Index o = 0; o < 2; ++o) {
    const OutputModel& out = model.outputs[static_cast<std::size_t>(o)];
    MatrixXd k = kernel_matrix_of(kernel, out.log_parameters, model.training_inputs, model.training_inputs);
    k.diagonal().array() += out.noise_variance() + out.jitter;
    covariance.block(o * n, o * n, n, n) = k;
    y.segment(o * n, n) = (data.outputs.col(o).array() - out.target_mean) / out.target_scale;
    for (Index i = 0; i < n; ++i) {
      const Eigen::Vector2d q = data.inputs.row(i).segment<2>(0), dq = data.inputs.row(i).segment<2>(2),
                            ddq = data.inputs.row(i).segment<2>(4);
      regressor.evaluate(q.data(), dq.data(), ddq.data(), model.rigid_body.coulomb_velocity.data());
      for (Index c = 0; c < p; ++c) {
        h(o * n + i, c) = regressor.matrix()(o, model.rigid_body.columns[static_cast<std::size_t>(c)]) /
                          (model.rigid_body.column_scale[c] * out.target_scale);
      }
    }
  }
  const double sd = FitOptions{}.basis_prior.sd;
  const Eigen::LLT<MatrixXd> ky(covariance);
  const MatrixXd a = MatrixXd::Identity(p, p) / (sd * sd) + h.transpose() * ky.solve(h);
  const VectorXd mean = a.llt().solve(h.transpose() * ky.solve(y));
  const MatrixXd beta_covariance = a.inverse();
  for (Index o = 0; o < 2; ++o) {
    const OutputModel& out = model.outputs[static_cast<std::size_t>(o)];
    for (std::size_t k = 0; k < out.basis_columns.size(); ++k) {
      const Index c = out.basis_columns[k];
      EXPECT_NEAR(out.basis_mean[static_cast<Index>(k)], mean[c], 1e-7 * std::max(1.0, std::abs(mean[c]))) << o << " " << c;
      for (std::size_t l = 0; l < out.basis_columns.size(); ++l) {
        const Index d = out.basis_columns[l];
        EXPECT_NEAR(out.basis_covariance(static_cast<Index>(k), static_cast<Index>(l)), beta_covariance(c, d),
                    1e-7 * beta_covariance.diagonal().maxCoeff());
      }
    }
  }
  // The hyperparameters are a stationary point of the joint LML in the noise variances (no bound
  // is near them), to the optimiser's tolerance.
  const auto joint = [&](Index o, double log_noise) {
    MatrixXd c = covariance;
    const OutputModel& out = model.outputs[static_cast<std::size_t>(o)];
    c.block(o * n, o * n, n, n).diagonal().array() += std::exp(log_noise) - out.noise_variance();
    return dense_log_likelihood(c + h * h.transpose() * (sd * sd), y);
  };
  for (Index o = 0; o < 2; ++o) {
    const double at = std::log(model.outputs[static_cast<std::size_t>(o)].noise_variance());
    const double slope = (joint(o, at + 1e-4) - joint(o, at - 1e-4)) / 2e-4;
    EXPECT_LT(std::abs(slope), 0.05) << "output " << o;
  }
}

TEST(RigidBodyBasis, APhysicalResidualIsRecoveredFarOutsideTheTrainingStates) {
  // Trained on states within the box, tested at 2.5 times its size: the basis carries the
  // physics there, the GP alone could not.
  const Dataset train = physical_dataset(150, 1.0, 21, 0.005);
  const Dataset far = physical_dataset(100, 2.5, 41, 0.0);
  for (const auto& [share, method] : {std::pair{RigidBodyBasisOptions::Share::outputs, ModelMethod::exact},
                                      std::pair{RigidBodyBasisOptions::Share::none, ModelMethod::exact},
                                      std::pair{RigidBodyBasisOptions::Share::outputs, ModelMethod::vfe},
                                      std::pair{RigidBodyBasisOptions::Share::none, ModelMethod::fitc}}) {
    SCOPED_TRACE(std::string(method_name(method)) + (share == RigidBodyBasisOptions::Share::none ? " share none" : " shared"));
    FitOptions options = rbd_options(share);
    options.method = method;
    if (method != ModelMethod::exact) options.inducing = 30;
    const Model model = fit_gp(train, options).model;
    FitOptions plain;
    plain.kernel = "se_ard";
    plain.threads = 1;
    const Model gp_only = fit_gp(train, plain).model;
    Predictor with_basis(std::make_shared<Model>(model)), without(std::make_shared<Model>(gp_only));
    MatrixXd mean(far.rows(), 2), variance(far.rows(), 2), mean_gp(far.rows(), 2), variance_gp(far.rows(), 2);
    ASSERT_EQ(with_basis.predict_batch(far.inputs, mean, variance), PredictStatus::ok);
    ASSERT_EQ(without.predict_batch(far.inputs, mean_gp, variance_gp), PredictStatus::ok);
    for (Index o = 0; o < 2; ++o) {
      const VectorXd truth = far.outputs.col(o);
      const double error = (mean.col(o) - truth).norm(), error_gp = (mean_gp.col(o) - truth).norm();
      // The physical part is recovered; what is left is the GP's share of the smooth extra effect.
      EXPECT_LT(error, 0.1 * truth.norm()) << "output " << o;
      EXPECT_LT(error, 0.25 * error_gp) << "output " << o;
    }
  }
}

TEST(RigidBodyBasis, TheLmlGradientInTheBasisColumnsIsTheFiniteDifference) {
  const SmallProblem p = small_problem(30, 15, (VectorXd(4) << 0.1, -0.2, 0.3, std::log(0.1)).finished());
  const MatrixXd &z = p.z, &h = p.h;
  const VectorXd &y = p.y, &theta = p.theta;
  const Kernel& kernel = p.kernel;
  for (const BasisPrior::Kind kind : {BasisPrior::Kind::normal, BasisPrior::Kind::vague, BasisPrior::Kind::information}) {
    ExactGpOptions options;
    options.threads = 1;
    options.basis_prior.kind = kind;
    options.basis_prior.sd = 2.0;
    if (kind == BasisPrior::Kind::information) {  // what the shared fit passes: precision and information
      options.basis_prior.precision = (MatrixXd(3, 3) << 2.0, 0.3, -0.2, 0.3, 1.0, 0.1, -0.2, 0.1, 0.5).finished();
      options.basis_prior.information = (VectorXd(3) << 0.5, -1.0, 0.25).finished();
    }
    ExactGp gp(kernel, z, y, options, h);
    ASSERT_TRUE(gp.log_marginal_likelihood(theta, true).ok);
    const MatrixXd gradient = gp.basis_gradient();
    ASSERT_EQ(gradient.rows(), 30);
    ASSERT_EQ(gradient.cols(), 3);
    const auto value_with = [&](Index i, Index k, double step) {
      ExactGp moved(kernel, z, y, options, h);
      VectorXd column = h.col(k);
      column[i] += step;
      moved.set_basis_column(k, column);
      return moved.log_marginal_likelihood(theta, false).value;
    };
    for (const auto& [i, k] : {std::pair<Index, Index>{0, 0}, {7, 1}, {29, 2}, {12, 0}, {3, 2}}) {
      const double numeric = (value_with(i, k, 1e-6) - value_with(i, k, -1e-6)) / 2e-6;
      EXPECT_NEAR(gradient(i, k), numeric, 1e-6 * std::max(1.0, std::abs(numeric))) << i << ", " << k;
    }
  }
}

TEST(RigidBodyBasis, TheLearnedCoulombColumnHasUnitRmsAndItsLogDerivativeIsTheFiniteDifference) {
  const VectorXd velocity = test_support::random_normal(50, 1, 91).col(0) * 0.2;
  for (const double v_c : {0.002, 0.02, 0.3}) {
    VectorXd h, derivative, up, down;
    const double r = coulomb_basis_column(velocity, std::log(v_c), 2.0, h, &derivative);
    EXPECT_NEAR(std::sqrt((2.0 * h).squaredNorm() / 50.0), 1.0, 1e-12);
    EXPECT_NEAR(r * 2.0 * h[7], std::tanh(velocity[7] / v_c), 1e-12);
    coulomb_basis_column(velocity, std::log(v_c) + 1e-6, 2.0, up);
    coulomb_basis_column(velocity, std::log(v_c) - 1e-6, 2.0, down);
    EXPECT_LT((derivative - (up - down) / 2e-6).cwiseAbs().maxCoeff(), 1e-6) << v_c;
  }
}

TEST(RigidBodyBasis, TheCoulombVelocityIsLearnedByTheEvidenceAndTheOffsetIsFound) {
  // Joint 1's friction smooths over 0.05 rad/s, joint 2's over 0.02; the fit starts at 0.01.
  // Its torque sensor reads 0.2 N m too high, joint 2's 0.1 N m too low.
  const double truth[2] = {0.05, 0.02};
  const Dataset data = physical_dataset(200, 1.0, 51, 0.005, truth, Eigen::Vector2d(0.2, -0.1));
  for (const auto share : {RigidBodyBasisOptions::Share::outputs, RigidBodyBasisOptions::Share::none}) {
    SCOPED_TRACE(share == RigidBodyBasisOptions::Share::none ? "share none" : "shared");
    const FitResult learned = fit_gp(data, rbd_options(share));
    FitOptions fixed_options = rbd_options(share);
    fixed_options.rigid_body.coulomb = RigidBodyBasisOptions::CoulombVelocity::fixed;
    const FitResult fixed = fit_gp(data, fixed_options);
    for (Index o = 0; o < 2; ++o) {
      const auto& report = learned.outputs[static_cast<std::size_t>(o)];
      EXPECT_TRUE(report.coulomb_velocity_learned);
      EXPECT_NEAR(report.coulomb_velocity, truth[o], 0.1 * truth[o]) << "output " << o;
      EXPECT_EQ(learned.model.rigid_body.coulomb_velocity[o], report.coulomb_velocity);
      EXPECT_FALSE(fixed.outputs[static_cast<std::size_t>(o)].coulomb_velocity_learned);
      EXPECT_EQ(fixed.outputs[static_cast<std::size_t>(o)].coulomb_velocity, 0.01);
      // The evidence prefers the learned v_c (with the shared basis each output's LML is given
      // the others' data, so compare the sums).
      const auto it = std::find(report.basis_names.begin(), report.basis_names.end(), o == 0 ? "tau0_joint1" : "tau0_joint2");
      ASSERT_NE(it, report.basis_names.end());
      const Index k = it - report.basis_names.begin();
      EXPECT_NEAR(report.basis_mean[k], o == 0 ? 0.2 : -0.1, 0.05) << "offset of output " << o;
    }
    EXPECT_GT(learned.outputs[0].log_marginal_likelihood + learned.outputs[1].log_marginal_likelihood,
              fixed.outputs[0].log_marginal_likelihood + fixed.outputs[1].log_marginal_likelihood);
    // A model file keeps each joint's v_c.
    const Model read = model_from_json(model_to_json(learned.model));
    EXPECT_EQ(read.rigid_body.coulomb_velocity, learned.model.rigid_body.coulomb_velocity);
  }
  // Sparse methods learn it on an exact subset of the rows, then hold it.
  FitOptions sparse = rbd_options(RigidBodyBasisOptions::Share::none);
  sparse.method = ModelMethod::vfe;
  sparse.inducing = 40;
  const FitResult vfe = fit_gp(data, sparse);
  for (Index o = 0; o < 2; ++o) {
    EXPECT_NEAR(vfe.outputs[static_cast<std::size_t>(o)].coulomb_velocity, truth[o], 0.1 * truth[o]) << "output " << o;
  }
}

// Joint 1's torque sensor reads a different offset in each of four runs; joint 2's has none.
// TorqueOffset::run fits their spread s_b with the hyperparameters: the joint's column is their
// mean, the model's noise holds s_b^2, and the evidence prefers it to one offset for every run.
TEST(RigidBodyBasis, AnOffsetPerRunIsARandomEffectAroundTheJointsOffset) {
  const double run_offset[4] = {0.3, -0.2, 0.5, -0.1};
  Dataset data = physical_dataset(240, 1.0, 61, 0.005);
  data.run_labels.resize(data.rows());
  for (Index i = 0; i < data.rows(); ++i) {
    data.run_labels[i] = static_cast<double>(i / 60);
    data.outputs(i, 0) += run_offset[i / 60];
  }
  FitOptions options = rbd_options(RigidBodyBasisOptions::Share::none);
  options.rigid_body.coulomb = RigidBodyBasisOptions::CoulombVelocity::fixed;
  const FitResult joint = fit_gp(data, options);
  options.rigid_body.torque_offset = RigidBodyBasisOptions::TorqueOffset::run;
  const FitResult run = fit_gp(data, options);
  for (std::size_t o = 0; o < 2; ++o) {
    const OutputFitReport& r = run.outputs[o];
    ASSERT_EQ(r.parameter_names.back(), kRunOffsetVarianceName);
    EXPECT_TRUE(std::isnan(joint.outputs[o].run_offset_sd));
    const double sb2 = std::exp(r.log_parameters[r.log_parameters.size() - 1]);
    const double sn2 = std::exp(r.log_parameters[r.log_parameters.size() - 2]);
    const OutputModel& m = run.model.outputs[o];
    EXPECT_NEAR(m.noise_variance(), sn2 + sb2, 1e-12 * (sn2 + sb2)) << o;
    EXPECT_DOUBLE_EQ(run.model.provenance.outputs[o].run_offset_variance, sb2);
    EXPECT_NEAR(r.run_offset_sd, std::sqrt(sb2) * m.target_scale, 1e-12);
  }
  // The four offsets' sample sd is 0.33 N m; joint 2's is nothing.
  EXPECT_GT(run.outputs[0].run_offset_sd, 0.2);
  EXPECT_LT(run.outputs[0].run_offset_sd, 0.5);
  EXPECT_LT(run.outputs[1].run_offset_sd, 0.01);
  const auto& names = run.outputs[0].basis_names;
  const auto k = std::find(names.begin(), names.end(), "tau0_joint1") - names.begin();
  ASSERT_LT(static_cast<std::size_t>(k), names.size());
  EXPECT_NEAR(run.outputs[0].basis_mean[k], 0.125, 0.2);
  EXPECT_GT(run.outputs[0].log_marginal_likelihood, joint.outputs[0].log_marginal_likelihood + 10.0);
  // The model file keeps s_b^2; a window of new rows cannot extend such a model.
  EXPECT_DOUBLE_EQ(model_from_json(model_to_json(run.model)).provenance.outputs[0].run_offset_variance,
                   run.model.provenance.outputs[0].run_offset_variance);
  EXPECT_TRUE(contains(error_message([&] { runtime::OnlineGp online(std::make_shared<const Model>(run.model), {}); },
                                     ErrorCode::usage), "correlated noise"));
  // Retraining's refits have no runs.
  RetrainingOptions retraining;
  retraining.fit = options;
  EXPECT_TRUE(contains(error_message([&] { Retrainer r(std::make_shared<const Model>(run.model), retraining); }, ErrorCode::usage),
                       "no offset per run"));
  // It needs the runs, two or more, and the exact method.
  EXPECT_TRUE(contains(error_message([&] { fit_gp(without_time(data), options); }, ErrorCode::usage), "needs the rows' runs"));
  Dataset one_run = data;
  one_run.run_labels.setZero();
  EXPECT_TRUE(contains(error_message([&] { fit_gp(one_run, options); }, ErrorCode::usage), "two or more runs"));
  FitOptions loo = options;
  loo.objective = FitOptions::Objective::loo;
  EXPECT_TRUE(contains(error_message([&] { fit_gp(data, loo); }, ErrorCode::usage), "torque_offset run is fitted by objective lml"));
  options.method = ModelMethod::vfe;
  options.inducing = 20;
  EXPECT_TRUE(contains(error_message([&] { fit_gp(data, options); }, ErrorCode::usage),
                       "torque_offset run needs the exact method"));
}

TEST(RigidBodyBasis, ASharedCoulombVelocityIsOneForEveryJointByTheEvidenceOfAll) {
  const double same[2] = {0.03, 0.03};
  const Dataset data = physical_dataset(200, 1.0, 81, 0.005, same);
  for (const auto share : {RigidBodyBasisOptions::Share::outputs, RigidBodyBasisOptions::Share::none}) {
    FitOptions options = rbd_options(share);
    options.rigid_body.coulomb = RigidBodyBasisOptions::CoulombVelocity::shared;
    const FitResult fit = fit_gp(data, options);
    EXPECT_EQ(fit.model.rigid_body.coulomb_velocity[0], fit.model.rigid_body.coulomb_velocity[1]);
    EXPECT_NEAR(fit.model.rigid_body.coulomb_velocity[0], 0.03, 0.003);
    EXPECT_TRUE(fit.outputs[0].coulomb_velocity_learned && fit.outputs[1].coulomb_velocity_learned);
  }
  // Where the joints differ, the shared value lies between theirs.
  const double apart[2] = {0.05, 0.02};
  FitOptions options = rbd_options(RigidBodyBasisOptions::Share::none);
  options.rigid_body.coulomb = RigidBodyBasisOptions::CoulombVelocity::shared;
  const double v_c = fit_gp(physical_dataset(200, 1.0, 51, 0.005, apart), options).model.rigid_body.coulomb_velocity[0];
  EXPECT_GT(v_c, 0.02);
  EXPECT_LT(v_c, 0.05);
}

TEST(RigidBodyBasis, ThinningMeasuresWhatTheBasisLeavesWithItsOwnCoulombVelocity) {
  // A trajectory in time, 10 ms apart, whose friction smooths over 0.05 rad/s: with v_c fixed at
  // 0.01 the basis alone leaves a misfit at every reversal, correlated over the rows it takes;
  // with v_c fitted, the white noise.
  const Index n = 1500;
  MatrixXd x(n, 6);
  VectorXd time(n);
  for (Index i = 0; i < n; ++i) {
    const double t = 0.01 * static_cast<double>(i);
    time[i] = t;
    x.row(i) << std::sin(t), 0.8 * std::sin(1.3 * t), std::cos(t), 1.04 * std::cos(1.3 * t), -std::sin(t),
        -1.352 * std::sin(1.3 * t);
  }
  const double truth[2] = {0.05, 0.05};
  const MatrixXd e = test_support::random_normal(n, 2, 71);
  MatrixXd y(n, 2);
  for (Index j = 0; j < 2; ++j) y.col(j) = physical_residual(planar2_chain(), x, j, truth) + 0.005 * e.col(j);
  Dataset data = make_dataset(x, y, kInputs, {"residual1", "residual2"});
  data.time = time;
  FitOptions options = rbd_options(RigidBodyBasisOptions::Share::outputs);
  const auto learned = residual_autocorrelation(data, options);
  options.rigid_body.coulomb = RigidBodyBasisOptions::CoulombVelocity::fixed;
  const auto fixed = residual_autocorrelation(data, options);
  for (std::size_t o = 0; o < 2; ++o) {
    ASSERT_TRUE(learned[o].has_value() && fixed[o].has_value());
    EXPECT_LE(learned[o]->steps, 2) << "output " << o;
    EXPECT_GE(fixed[o]->steps, learned[o]->steps + 2) << "output " << o;
  }
}

TEST(RigidBodyBasis, OlderModelFilesWithOneCoulombVelocityAreRead) {
  const Dataset data = physical_dataset(40, 1.0, 61, 0.01);
  FitOptions options = rbd_options(RigidBodyBasisOptions::Share::outputs);
  options.rigid_body.coulomb = RigidBodyBasisOptions::CoulombVelocity::fixed;
  options.rigid_body.coulomb_velocity = 0.03;
  const Model model = fit_gp(data, options).model;
  auto json = model_to_json(model);
  EXPECT_EQ(json["version"], 5);
  ASSERT_TRUE(json["rigid_body"]["coulomb_velocity"].is_array());
  json["version"] = 4;
  json["rigid_body"]["coulomb_velocity"] = 0.03;
  json.erase("checksum");
  ModelLoadOptions unchecked;
  unchecked.verify_checksum = false;
  EXPECT_EQ(model_from_json(json, "old", unchecked).rigid_body.coulomb_velocity, VectorXd::Constant(2, 0.03));
  json["rigid_body"]["coulomb_velocity"] = std::vector<double>{0.03};
  EXPECT_TRUE(contains(error_message([&] { model_from_json(json, "old", unchecked); }, ErrorCode::bad_model), "coulomb_velocity"));
  json["rigid_body"]["coulomb_velocity"] = std::vector<double>{0.03, -0.01};
  EXPECT_TRUE(contains(error_message([&] { model_from_json(json, "old", unchecked); }, ErrorCode::bad_model),
                       "coulomb_velocity is not finite and positive"));
}

TEST(RigidBodyBasis, ModelFilesRoundTripAndThePredictorReadsTheRegressor) {
  const Dataset data = physical_dataset(60, 1.0, 31, 0.01);
  const Model model = fit_gp(data, rbd_options(RigidBodyBasisOptions::Share::outputs)).model;
  const MatrixXd test = random_states(7, 1.4, 8);
  Predictor original(std::make_shared<Model>(model));
  MatrixXd mean(7, 2), variance(7, 2);
  ASSERT_EQ(original.predict_batch(test, mean, variance), PredictStatus::ok);
  // The predictor's mean is the formula's: target_mean + target_scale (k^T alpha + h^T beta).
  RigidBodyRegressor regressor(model.rigid_body.chain);
  const Kernel kernel = Kernel::parse("se_ard", 6);
  for (Index i = 0; i < test.rows(); ++i) {
    const Eigen::Vector2d q = test.row(i).segment<2>(0), dq = test.row(i).segment<2>(2), ddq = test.row(i).segment<2>(4);
    regressor.evaluate(q.data(), dq.data(), ddq.data(), model.rigid_body.coulomb_velocity.data());
    const MatrixXd zi = ((test.row(i).transpose() - model.input_standardization.mean).cwiseQuotient(model.input_standardization.scale)).transpose();
    for (Index o = 0; o < 2; ++o) {
      const OutputModel& out = model.outputs[static_cast<std::size_t>(o)];
      double basis = 0.0;
      for (std::size_t k = 0; k < out.basis_columns.size(); ++k) {
        const Index c = out.basis_columns[k];
        basis += regressor.matrix()(out.basis_joint, model.rigid_body.columns[static_cast<std::size_t>(c)]) /
                 (model.rigid_body.column_scale[c] * out.target_scale) * out.basis_mean[static_cast<Index>(k)];
      }
      const double gp = kernel_matrix_of(kernel, out.log_parameters, zi, model.training_inputs).row(0).dot(out.alpha);
      EXPECT_NEAR(mean(i, o), out.target_mean + out.target_scale * (gp + basis), 1e-9 * std::max(1.0, std::abs(mean(i, o))));
    }
  }
  for (const char* extension : {".json", ".cbor"}) {
    const std::string path = std::string(GPCOMP_BINARY_DIR) + "/rigid_body_basis_model" + extension;
    save_model(model, path);
    const Model loaded = *load_model(path);
    ASSERT_EQ(loaded.basis, BasisFamily::rbd);
    EXPECT_EQ(loaded.basis_names, model.basis_names);
    EXPECT_EQ(loaded.rigid_body.columns, model.rigid_body.columns);
    Predictor reloaded(std::make_shared<Model>(loaded));
    MatrixXd mean2(7, 2), variance2(7, 2);
    ASSERT_EQ(reloaded.predict_batch(test, mean2, variance2), PredictStatus::ok);
    EXPECT_EQ(mean2, mean);
    EXPECT_EQ(variance2, variance);
  }
  // A broken chain in the file is refused with what is wrong.
  const ModelLoadOptions unchecked{.verify_checksum = false};
  nlohmann::json document = model_to_json(model);
  document["rigid_body"]["joints"][0]["axis"] = {0.0, 2.0, 0.0};
  EXPECT_TRUE(contains(error_message([&] { model_from_json(document, "bad.json", unchecked); }, ErrorCode::bad_model),
                       "the axis is not a unit vector"));
  document = model_to_json(model);
  document["rigid_body"]["ddq_inputs"] = {4, 9};
  EXPECT_TRUE(contains(error_message([&] { model_from_json(document, "bad.json", unchecked); }, ErrorCode::bad_model),
                       "out of range"));
  document = model_to_json(model);
  for (int j = 0; j < 70; ++j) document["rigid_body"]["joints"].push_back(document["rigid_body"]["joints"][0]);
  EXPECT_TRUE(contains(error_message([&] { model_from_json(document, "bad.json", unchecked); }, ErrorCode::bad_model),
                       "joints has 72 entries, more than 64"));
  document = model_to_json(model);
  document["rigid_body"]["column_scale"] = std::vector<double>(model.rigid_body.columns.size(), 1e-320);  // subnormal
  EXPECT_TRUE(contains(error_message([&] { model_from_json(document, "bad.json", unchecked); }, ErrorCode::bad_model),
                       "not a normal number"));
  document = model_to_json(model);
  document["outputs"][1]["basis"]["joint"] = 2;
  EXPECT_TRUE(contains(error_message([&] { model_from_json(document, "bad.json", unchecked); }, ErrorCode::bad_model),
                       "basis_joint is not one of the chain's joints"));
}

TEST(RigidBodyBasis, FitOptionsOutOfRangeAreRefused) {
  const Dataset data = physical_dataset(30, 1.0, 51, 0.01);
  FitOptions options = rbd_options(RigidBodyBasisOptions::Share::outputs);
  options.basis_prior = parse_basis_prior("vague");
  EXPECT_TRUE(contains(error_message([&] { fit_gp(data, options); }, ErrorCode::usage), "share none"));
  options = rbd_options(RigidBodyBasisOptions::Share::none);
  options.rigid_body.chain.joints[1].axis = Eigen::Vector3d(0.0, 2.0, 0.0);
  EXPECT_TRUE(contains(error_message([&] { fit_gp(data, options); }, ErrorCode::usage),
                       "rbd basis: joint 'joint2': the axis is not a unit vector"));
  options = rbd_options(RigidBodyBasisOptions::Share::none);
  options.rigid_body.chain.joints.clear();
  EXPECT_TRUE(contains(error_message([&] { fit_gp(data, options); }, ErrorCode::usage), "needs the nominal chain"));
  options = rbd_options(RigidBodyBasisOptions::Share::outputs);
  options.method = ModelMethod::vfe;
  options.inducing = 10;
  options.optimize_inducing = true;
  EXPECT_TRUE(contains(error_message([&] { fit_gp(data, options); }, ErrorCode::usage), "does not move inducing inputs"));
}

// One process, counting the collective calls through which a fit works on its rows (moments,
// ranges, gathers for k-means, broadcasts).
class CountingSplit : public RowSplit {
 public:
  int process() const override { return 0; }
  int processes() const override { return 1; }
  Index total(Index local) const override { return local; }
  VectorXd sum_groups(const Eigen::Ref<const MatrixXd>& partials, int first_group) const override {
    ++calls;
    return single_process().sum_groups(partials, first_group);
  }
  void min_max(VectorXd& low, VectorXd& high) const override {
    ++calls;
    single_process().min_max(low, high);
  }
  MatrixXd gather_rows(const Eigen::Ref<const MatrixXd>& local) const override {
    ++calls;
    return single_process().gather_rows(local);
  }
  void broadcast(Eigen::Ref<MatrixXd> values) const override {
    ++calls;
    single_process().broadcast(values);
  }
  mutable int calls = 0;
};

// fit.hpp's promise: options are checked before any work. The shared basis's refusals come before
// the inputs' moments and the inducing inputs' k-means, which once ran first.
TEST(RigidBodyBasis, SharedBasisRefusalsComeBeforeAnyWorkOnTheRows) {
  const Dataset data = physical_dataset(30, 1.0, 51, 0.01);
  FitOptions options = rbd_options(RigidBodyBasisOptions::Share::outputs);
  options.method = ModelMethod::vfe;
  options.inducing = 10;
  options.optimize_inducing = true;
  CountingSplit split;
  EXPECT_TRUE(contains(error_message([&] { fit_gp(data, options, split); }, ErrorCode::usage), "does not move inducing inputs"));
  EXPECT_EQ(split.calls, 0);
  options = rbd_options(RigidBodyBasisOptions::Share::outputs);
  options.basis_prior = parse_basis_prior("vague");
  EXPECT_TRUE(contains(error_message([&] { fit_gp(data, options, split); }, ErrorCode::usage), "share none"));
  EXPECT_EQ(split.calls, 0);
  options.rigid_body.inputs.q = {"q1"};  // one name for a chain of two joints
  options.basis_prior = parse_basis_prior("normal:10");
  EXPECT_TRUE(contains(error_message([&] { fit_gp(data, options, split); }, ErrorCode::usage), "1 q inputs given for a chain of 2"));
  EXPECT_EQ(split.calls, 0);
  // The counter counts: a fit the checks let through works through the split.
  options = rbd_options(RigidBodyBasisOptions::Share::outputs);
  options.optimizer.name = "none";
  fit_gp(data, options, split);
  EXPECT_GT(split.calls, 0);
}

}  // namespace
}  // namespace gpcomp::train
