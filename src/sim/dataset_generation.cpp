#include "gpcomp/sim/dataset_generation.hpp"

#include <cmath>
#include <cstddef>
#include <system_error>
#include <utility>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/csv.hpp"
#include "plant_loop.hpp"

namespace gpcomp::sim {
namespace {

void check_noise(double noise) {
  if (!std::isfinite(noise) || noise < 0.0) {
    std::string message = "noise must be a non-negative standard deviation, got ";
    table::append_number(message, noise);
    throw Error(ErrorCode::usage, message);
  }
}

// The pendulum's reference as the design notes compute it: sampled positions, differentiated
// numerically twice (np.gradient); planar2's derivatives are analytic.
detail::Reference pendulum_reference(std::size_t n, double dt) {
  const MultiSine excitation = pendulum_excitation();
  Eigen::VectorXd q_des(static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) q_des[static_cast<Eigen::Index>(k)] = excitation.position(static_cast<double>(k) * dt);
  Eigen::VectorXd dq_des = gradient(q_des, dt);
  Eigen::VectorXd ddq_des = gradient(dq_des, dt);
  return [q_des = std::move(q_des), dq_des = std::move(dq_des), ddq_des = std::move(ddq_des)](std::size_t k, double) {
    const auto i = static_cast<Eigen::Index>(k);
    return detail::ReferencePoint{Eigen::VectorXd::Constant(1, q_des[i]), Eigen::VectorXd::Constant(1, dq_des[i]),
                                  Eigen::VectorXd::Constant(1, ddq_des[i])};
  };
}

// The table's columns: t, then per joint q and tau (raw log) or q, dq, the acceleration input and
// the residual.
std::vector<std::string> dataset_columns(const GenerationOptions& options, int joints) {
  std::vector<std::string> names = {"t"};
  std::vector<const char*> quantities = {"q", "tau"};
  if (!options.raw_log) quantities = {"q", "dq", options.recipe == LabelRecipe::notes ? "ddq_des" : "ddq", "residual"};
  for (const char* quantity : quantities) {
    for (int j = 0; j < joints; ++j) names.push_back(detail::joint_column(quantity, j));
  }
  return names;
}

// The computed-torque controller on the nominal model, and a row of the table every
// `record_every` steps (see the header comment for the recipes).
class DatasetRun final : public detail::PlantRun {
 public:
  DatasetRun(const GenerationOptions& options, const detail::Plant& plant, PdGains gains, table::Table& table)
      : options_(options), plant_(plant), gains_(gains), table_(table), noise_(options.seed) {}

  detail::AppliedTorque control(const detail::LoopStep& step) override {
    const Eigen::VectorXd v = detail::commanded_acceleration(gains_, step);
    return {plant_, plant_.nominal_id(step.state.q, step.state.dq, v)};
  }

  void record(const detail::LoopStep& step, const detail::AppliedTorque& applied, const detail::PlantState& next) override {
    const auto every = static_cast<std::size_t>(options_.record_every);
    if (step.k % every != 0) return;
    const auto row = static_cast<Eigen::Index>(step.k / every);
    const Eigen::VectorXd& tau = applied.tau;
    const int n = plant_.joints;
    if (options_.raw_log) {
      table_.values.row(row) << step.t, step.state.q.transpose(), tau.transpose();
      add_noise(row, 1 + n, options_.noise);  // torque sensor, then encoders
      add_noise(row, 1, options_.position_noise);
      return;
    }
    const Eigen::VectorXd ddq = plant_.acceleration(step.state.q, step.state.dq, tau);
    const bool notes = options_.recipe == LabelRecipe::notes;
    // notes: the state after the step with the desired acceleration (the textbook's mix of times).
    const detail::PlantState& inputs = notes ? next : step.state;
    const Eigen::VectorXd& acceleration = notes ? step.reference.ddq : ddq;
    const Eigen::VectorXd residual = tau - plant_.nominal_id(inputs.q, inputs.dq, ddq);
    table_.values.row(row) << step.t, inputs.q.transpose(), inputs.dq.transpose(), acceleration.transpose(),
        residual.transpose();
    add_noise(row, 1 + 3 * n, options_.noise);
  }

 private:
  // Noise of standard deviation sd on the joints' columns from `first` on, joint by joint.
  void add_noise(Eigen::Index row, Eigen::Index first, double sd) {
    if (sd <= 0.0) return;
    for (Eigen::Index j = 0; j < plant_.joints; ++j) table_.values(row, first + j) += sd * noise_();
  }

  const GenerationOptions& options_;
  const detail::Plant& plant_;
  PdGains gains_;
  table::Table& table_;
  GaussianNoise noise_;
};

table::Table simulate_dataset(const GenerationOptions& options) {
  const std::size_t n = sample_count(options.duration, options.dt);
  const bool planar2 = options.plant == SimulatedPlant::planar2;
  const detail::Plant plant = detail::make_plant(options.plant, options.nominal);
  const detail::Reference reference =
      planar2 ? detail::analytic_reference(planar2_excitation()) : pendulum_reference(n, options.dt);
  table::Table table;
  table.column_names = dataset_columns(options, plant.joints);
  const auto every = static_cast<std::size_t>(options.record_every);
  table.values.resize(static_cast<Eigen::Index>((n + every - 1) / every), static_cast<Eigen::Index>(table.column_names.size()));
  DatasetRun run(options, plant, planar2 ? planar2_gains : pendulum_gains, table);
  detail::run_plant_loop(reference, n, options.dt, detail::starting_state(options.plant, reference(0, 0.0)), run);
  return table;
}

}  // namespace

const char* plant_name(SimulatedPlant plant) noexcept {
  switch (plant) {
    case SimulatedPlant::pendulum: return "pendulum";
    case SimulatedPlant::planar2: return "planar2";
  }
  return "unknown";
}

const char* recipe_name(LabelRecipe recipe) noexcept {
  switch (recipe) {
    case LabelRecipe::consistent: return "consistent";
    case LabelRecipe::notes: return "notes";
  }
  return "unknown";
}

MultiSine pendulum_excitation() {
  MultiSine q;
  q.offset = 0.0;
  q.amplitudes = Eigen::VectorXd::Constant(1, 0.5);
  q.frequencies = Eigen::VectorXd::Constant(1, 2.0);
  q.phases = Eigen::VectorXd::Zero(1);
  return q;
}

MultiSineTrajectory planar2_excitation() {
  // Incommensurate frequencies between 0.7 and 6.1 rad/s spread the samples over the workspace;
  // the amplitudes add up to 0.9 rad, so each joint stays within 0.9 rad of its offset.
  MultiSine q1;
  q1.offset = 0.3;
  q1.amplitudes = (Eigen::VectorXd(4) << 0.40, 0.25, 0.15, 0.10).finished();
  q1.frequencies = (Eigen::VectorXd(4) << 0.7, 1.9, 3.7, 5.3).finished();
  q1.phases = (Eigen::VectorXd(4) << 0.0, 1.1, 2.3, 0.4).finished();
  MultiSine q2;
  q2.offset = 0.6;
  q2.amplitudes = (Eigen::VectorXd(4) << 0.35, 0.30, 0.15, 0.10).finished();
  q2.frequencies = (Eigen::VectorXd(4) << 1.1, 2.3, 4.1, 6.1).finished();
  q2.phases = (Eigen::VectorXd(4) << 0.5, 1.7, 0.9, 2.9).finished();
  MultiSineTrajectory t;
  t.joints = {q1, q2};
  return t;
}

GenerationOptions default_generation_options(SimulatedPlant plant) {
  GenerationOptions options;
  options.plant = plant;
  if (plant == SimulatedPlant::planar2) {
    options.duration = 40.0;
    options.dt = 0.005;
    options.record_every = 4;
  }
  return options;
}

table::Table generate_dataset(const GenerationOptions& options) {
  check_noise(options.noise);
  check_noise(options.position_noise);
  if (options.position_noise > 0.0 && !options.raw_log) throw Error(ErrorCode::usage, "--position-noise applies to raw logs only");
  if (options.raw_log && options.recipe != LabelRecipe::consistent) {
    throw Error(ErrorCode::usage, "a raw log has no labels: --raw-log takes no --recipe notes");
  }
  if (options.record_every < 1) throw Error(ErrorCode::usage, "record_every must be at least 1");
  if (options.plant == SimulatedPlant::pendulum && options.record_every != 1) {
    throw Error(ErrorCode::usage, "--record-every applies to planar2 only");
  }
  switch (options.plant) {
    case SimulatedPlant::pendulum:
    case SimulatedPlant::planar2: return simulate_dataset(options);
  }
  throw Error(ErrorCode::usage, "unknown plant");
}

}  // namespace gpcomp::sim
