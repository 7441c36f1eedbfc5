#include "gpcomp/sim/closed_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "gpcomp/runtime/error.hpp"
#include "plant_loop.hpp"

namespace gpcomp::sim {
namespace {

MultiSine sine(double offset, std::initializer_list<double> a, std::initializer_list<double> w,
               std::initializer_list<double> phi) {
  MultiSine s;
  s.offset = offset;
  s.amplitudes = Eigen::Map<const Eigen::VectorXd>(a.begin(), static_cast<Eigen::Index>(a.size()));
  s.frequencies = Eigen::Map<const Eigen::VectorXd>(w.begin(), static_cast<Eigen::Index>(w.size()));
  s.phases = Eigen::Map<const Eigen::VectorXd>(phi.begin(), static_cast<Eigen::Index>(phi.size()));
  return s;
}

}  // namespace

const char* controller_name(Controller c) noexcept {
  switch (c) {
    case Controller::nominal: return "nominal";
    case Controller::gp: return "nominal+gp";
    case Controller::true_model: return "true_model";
  }
  return "?";
}

const char* policy_name(CompensationPolicy p) noexcept { return p == CompensationPolicy::full ? "full" : "confidence"; }

double unexplained_share(double variance, double prior_variance) noexcept {
  return std::clamp(variance / std::max(prior_variance, 1e-300), 0.0, 1.0);
}

double compensation_weight(CompensationPolicy policy, double variance, double prior_variance) noexcept {
  return policy == CompensationPolicy::full ? 1.0 : 1.0 - unexplained_share(variance, prior_variance);
}

TrackingOptions pendulum_tracking(double amplitude) {
  TrackingOptions o;
  o.plant = SimulatedPlant::pendulum;
  o.reference.joints = {sine(0.0, {amplitude}, {1.0}, {0.0})};
  o.duration = 3.0;
  o.dt = 0.002;
  o.gains = {80.0, 20.0};
  return o;
}

MultiSineTrajectory planar2_test_trajectory(double s) {
  // Frequencies and phases unlike the training excitation's (planar2_excitation), the same offsets
  // and a smaller total amplitude (0.7 rad per joint), so the test stays inside the trained region.
  MultiSineTrajectory t;
  t.joints = {sine(0.3, {0.30 * s, 0.25 * s, 0.15 * s}, {0.9, 2.6, 4.4}, {0.7, 2.0, 0.3}),
              sine(0.6, {0.30 * s, 0.25 * s, 0.15 * s}, {1.3, 2.9, 5.0}, {1.9, 0.2, 2.4})};
  return t;
}

TrackingOptions planar2_tracking(double amplitude_scale) {
  TrackingOptions o;
  o.plant = SimulatedPlant::planar2;
  o.reference = planar2_test_trajectory(amplitude_scale);
  o.duration = 10.0;
  o.dt = 0.002;
  o.gains = planar2_gains;
  return o;
}

PdGains scheduled_gains(const TrackingOptions::GainSchedule& schedule, double kp) {
  return {kp, schedule.floor.kd * std::sqrt(kp / schedule.floor.kp)};
}

void tracking_start(const TrackingOptions& options, Eigen::VectorXd& q, Eigen::VectorXd& dq) {
  detail::PlantState start = detail::starting_state(options.plant, detail::analytic_reference(options.reference)(0, 0.0));
  q = std::move(start.q);
  dq = std::move(start.dq);
}

InverseDynamics nominal_inverse_dynamics(const TrackingOptions& options) {
  return detail::make_plant(options.plant, options.nominal).nominal_id;
}

InverseDynamics true_inverse_dynamics(const TrackingOptions& options, bool changed) {
  return detail::make_plant(options.plant, options.nominal, changed ? options.payload_change.mass : 0.0).true_id;
}

namespace {

// What every control step reads: the options, the controller with its model and learner, and
// the plants.
struct TrackingLoop {
  const TrackingOptions& options;
  Controller controller;
  const ResidualModel& model;
  const ResidualLearner& learner;
  const detail::Plant& plant;    // its nominal_id is the controller's model; the truth before the change
  const detail::Plant& changed;  // the truth from the payload change on
  bool changes;                  // a payload change happens
  bool scheduled;                // gains follow the uncertainty (TrackingOptions::GainSchedule)
  int n;                         // joints
};

// What the loop carries from one step to the next besides the plant's state and the run it fills:
// the buffers the model and the learner are called with, the gains and the error sums.
struct TrackingState {
  explicit TrackingState(int n)
      : x(3 * n), mean(n), variance(n), prior(n), d_hat(n), weight(n), label_x(3 * n), label(n),
        squared_error(static_cast<std::size_t>(n), 0.0), steady_squared(static_cast<std::size_t>(n), 0.0),
        after_squared(static_cast<std::size_t>(n), 0.0), settled_squared(static_cast<std::size_t>(n), 0.0) {}

  Eigen::VectorXd x, mean, variance, prior;  // the residual model's query and answer
  Eigen::VectorXd d_hat, weight;             // the compensation applied at this step
  Eigen::VectorXd label_x, label;            // the learner's
  PdGains gains;
  double unsure = 0.0;  // rho of the previous step
  // Squared joint errors over the run, its steady part, before and after the settle time that
  // follows the payload change, and the steps each window holds.
  std::vector<double> squared_error, steady_squared, after_squared, settled_squared;
  std::size_t steady_count = 0, after_count = 0, settled_count = 0;
  double feedback_squared = 0.0;
};

// The run's trace columns and its per-step and per-joint storage, sized for `steps` steps.
TrackingRun empty_run(Controller controller, int n, std::size_t steps) {
  TrackingRun run;
  run.controller = controller;
  run.trace_columns = {"t"};
  for (int j = 0; j < n; ++j) {
    for (const char* c : {"q_des", "q", "tau", "d_hat", "weight"}) run.trace_columns.push_back(detail::joint_column(c, j));
  }
  run.trace.resize(static_cast<Eigen::Index>(steps), static_cast<Eigen::Index>(run.trace_columns.size()));
  run.joints.assign(static_cast<std::size_t>(n), JointErrors{});
  return run;
}

void check_gain_schedule(const TrackingOptions::GainSchedule& schedule) {
  if (!(schedule.floor.kp > 0.0 && schedule.floor.kd > 0.0 && schedule.kp_ceiling >= schedule.floor.kp &&
        std::isfinite(schedule.kp_ceiling) && schedule.rate > 0.0)) {
    throw Error(ErrorCode::usage, "the gain schedule needs kp_floor > 0, kd_floor > 0, a finite kp_ceiling >= kp_floor and a rate > 0");
  }
}

// Adds the step's tracking errors into the sums of the windows the step lies in, and into each
// joint's peak and final error.
void add_errors(const Eigen::VectorXd& error, bool steady, bool after_change, bool settled, TrackingState& s,
                TrackingRun& run) {
  for (int j = 0; j < static_cast<int>(run.joints.size()); ++j) {
    auto& e = run.joints[static_cast<std::size_t>(j)];
    const double abs_error = std::abs(error[j]);
    s.squared_error[static_cast<std::size_t>(j)] += abs_error * abs_error;
    if (steady) s.steady_squared[static_cast<std::size_t>(j)] += abs_error * abs_error;
    if (settled) s.settled_squared[static_cast<std::size_t>(j)] += abs_error * abs_error;
    else if (after_change) s.after_squared[static_cast<std::size_t>(j)] += abs_error * abs_error;
    e.max = std::max(e.max, abs_error);
    e.final = abs_error;
  }
  if (steady) ++s.steady_count;
  if (settled) ++s.settled_count;
  else if (after_change) ++s.after_count;
}

// The residual model's compensation at the query s.x, added to tau: the weights, d_hat, the
// uncertainty the gains follow at the next step, and the error bound's delta.
void compensate(const TrackingLoop& loop, TrackingState& s, TrackingRun& run, Eigen::VectorXd& tau) {
  const TrackingOptions& options = loop.options;
  const auto begin = std::chrono::steady_clock::now();
  const bool ok = loop.model(s.x, s.mean, s.variance, s.prior);
  run.model_seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());
  if (!ok) {
    ++run.model_failures;
    s.unsure = 1.0;
    if (options.error_bound) run.delta.push_back(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  s.unsure = 0.0;
  for (int j = 0; j < loop.n; ++j) {
    s.weight[j] = compensation_weight(options.policy, s.variance[j], s.prior[j]);
    s.unsure = std::max(s.unsure, unexplained_share(s.variance[j], s.prior[j]));
  }
  s.d_hat = s.weight.cwiseProduct(s.mean);
  tau += s.d_hat;
  if (options.error_bound) {
    const TrackingOptions::BoundAtStep b = options.error_bound(s.x, s.mean, s.variance, s.weight);
    run.delta.push_back(b.delta);
    run.outside_bound_domain += b.in_domain ? 0 : 1;
  }
}

// The controller's torque for the commanded acceleration v at the step's state and reference.
Eigen::VectorXd control_torque(const TrackingLoop& loop, const detail::Plant& truth, const Eigen::VectorXd& v,
                               const detail::LoopStep& step, TrackingState& s, TrackingRun& run) {
  const detail::PlantState& x = step.state;
  s.d_hat.setZero();
  s.weight.setZero();
  if (loop.controller == Controller::true_model) return truth.true_id(x.q, x.dq, v);
  Eigen::VectorXd tau = loop.plant.nominal_id(x.q, x.dq, v);
  if (loop.controller == Controller::gp) {
    s.x << x.q, x.dq, (loop.options.query == ResidualQuery::commanded ? v : step.reference.ddq);
    compensate(loop, s, run, tau);
  }
  return tau;
}

// Adds the feedback torque's square into the sum and both torques into the per-joint peaks.
void add_torque_peaks(const TrackingLoop& loop, const Eigen::VectorXd& v, const detail::LoopStep& step,
                      const Eigen::VectorXd& tau, TrackingState& s, TrackingRun& run) {
  const detail::PlantState& x = step.state;
  const Eigen::VectorXd feedback = loop.plant.nominal_id(x.q, x.dq, v) - loop.plant.nominal_id(x.q, x.dq, step.reference.ddq);
  s.feedback_squared += feedback.squaredNorm();
  for (int j = 0; j < loop.n; ++j) {
    auto jj = static_cast<std::size_t>(j);
    run.feedback_peak[jj] = std::max(run.feedback_peak[jj], std::abs(feedback[j]));
    run.torque_peak[jj] = std::max(run.torque_peak[jj], std::abs(tau[j]));
  }
}

// Hands the learner the step's consistent label, at the acceleration the plant realises under tau.
void teach(const TrackingLoop& loop, const detail::LoopStep& step, const detail::AppliedTorque& applied, TrackingState& s,
           TrackingRun& run) {
  const detail::PlantState& x = step.state;
  const Eigen::VectorXd ddq = applied.plant.acceleration(x.q, x.dq, applied.tau);
  s.label_x << x.q, x.dq, ddq;
  s.label = applied.tau - loop.plant.nominal_id(x.q, x.dq, ddq);
  const auto begin = std::chrono::steady_clock::now();
  loop.learner(s.label_x, s.label);
  run.model_seconds.back() += std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
}

// Control step k up to the torque: errors and gains at t, the torque and the trace row.
detail::AppliedTorque control_step(const TrackingLoop& loop, const detail::LoopStep& step, TrackingState& s, TrackingRun& run) {
  const TrackingOptions& options = loop.options;
  const double t = step.t;
  const detail::ReferencePoint& ref = step.reference;
  const detail::PlantState& x = step.state;
  // Errors are of the state the controller sees at t.
  const Eigen::VectorXd error = ref.q - x.q;
  const bool after_change = loop.changes && t >= options.payload_change.time;
  const bool settled = after_change && t >= options.payload_change.time + options.settle_time;
  const detail::Plant& truth = after_change ? loop.changed : loop.plant;
  add_errors(error, t >= options.steady_after, after_change, settled, s, run);
  if (loop.scheduled) {
    const auto& schedule = options.schedule;
    const double target = schedule.floor.kp + (schedule.kp_ceiling - schedule.floor.kp) * s.unsure;
    s.gains = scheduled_gains(schedule, std::min(target, s.gains.kp + schedule.rate * options.dt));
  }
  const auto k = static_cast<Eigen::Index>(step.k);
  run.states.row(k) << x.q.transpose(), x.dq.transpose();
  run.error_norm.push_back(error.norm());
  run.velocity_error_norm.push_back((ref.dq - x.dq).norm());
  run.kp.push_back(s.gains.kp);
  run.kd.push_back(s.gains.kd);
  const Eigen::VectorXd v = detail::commanded_acceleration(s.gains, step);
  Eigen::VectorXd tau = control_torque(loop, truth, v, step, s, run);
  add_torque_peaks(loop, v, step, tau, s, run);
  Eigen::RowVectorXd row(run.trace.cols());
  row[0] = t;
  for (int j = 0; j < loop.n; ++j) row.segment<5>(1 + 5 * j) << ref.q[j], x.q[j], tau[j], s.d_hat[j], s.weight[j];
  run.trace.row(k) = row;
  return {truth, std::move(tau)};
}

// The closed loop as the plant loop runs it: control_step chooses the torque; after the plant
// step, an online model learns the step's label.
class TrackingPlantRun final : public detail::PlantRun {
 public:
  TrackingPlantRun(const TrackingLoop& loop, TrackingState& state, TrackingRun& run) : loop_(loop), state_(state), run_(run) {}

  detail::AppliedTorque control(const detail::LoopStep& step) override { return control_step(loop_, step, state_, run_); }

  void record(const detail::LoopStep& step, const detail::AppliedTorque& applied, const detail::PlantState&) override {
    if (loop_.controller == Controller::gp && loop_.learner) teach(loop_, step, applied, state_, run_);
  }

 private:
  const TrackingLoop& loop_;
  TrackingState& state_;
  TrackingRun& run_;
};

// The RMS values of the run and of each joint's windows.
void finish_run(const TrackingState& s, std::size_t steps, TrackingRun& run) {
  run.feedback_rms = std::sqrt(s.feedback_squared / static_cast<double>(std::max<std::size_t>(steps, 1)));
  for (std::size_t j = 0; j < run.joints.size(); ++j) {
    auto& e = run.joints[j];
    e.rms = std::sqrt(s.squared_error[j] / static_cast<double>(steps));
    e.steady_rms = s.steady_count > 0 ? std::sqrt(s.steady_squared[j] / static_cast<double>(s.steady_count)) : 0.0;
    e.after_change_rms = s.after_count > 0 ? std::sqrt(s.after_squared[j] / static_cast<double>(s.after_count)) : 0.0;
    e.settled_rms = s.settled_count > 0 ? std::sqrt(s.settled_squared[j] / static_cast<double>(s.settled_count)) : 0.0;
  }
}

}  // namespace

TrackingRun simulate_tracking(const TrackingOptions& options, Controller controller, const ResidualModel& model,
                              const ResidualLearner& learner) {
  if (controller == Controller::gp && !model) throw Error(ErrorCode::usage, "the gp controller needs a residual model");
  const detail::Plant plant = detail::make_plant(options.plant, options.nominal);
  const bool changes = options.payload_change.time >= 0.0;
  if (changes && !(options.payload_change.mass >= 0.0 && std::isfinite(options.payload_change.mass))) {
    throw Error(ErrorCode::usage, "the payload change needs a mass >= 0 kg");
  }
  if (!(options.settle_time >= 0.0) || !std::isfinite(options.settle_time)) {
    throw Error(ErrorCode::usage, "the settle time after a payload change must be >= 0 s");
  }
  const detail::Plant changed = detail::make_plant(options.plant, options.nominal, changes ? options.payload_change.mass : 0.0);
  const int n = plant.joints;
  if (static_cast<int>(options.reference.joints.size()) != n) {
    throw Error(ErrorCode::usage, "reference has " + std::to_string(options.reference.joints.size()) +
                                      " joints, the plant " + std::to_string(n));
  }
  const std::size_t steps = sample_count(options.duration, options.dt);
  TrackingRun run = empty_run(controller, n, steps);
  TrackingState state(n);
  const bool scheduled = options.schedule.enabled && controller == Controller::gp;
  if (scheduled) check_gain_schedule(options.schedule);
  state.gains = scheduled ? options.schedule.floor : options.gains;
  run.states.resize(static_cast<Eigen::Index>(steps), 2 * n);
  run.feedback_peak.assign(static_cast<std::size_t>(n), 0.0);
  run.torque_peak.assign(static_cast<std::size_t>(n), 0.0);
  const TrackingLoop loop{options, controller, model, learner, plant, changed, changes, scheduled, n};
  TrackingPlantRun plant_run(loop, state, run);
  detail::PlantState start;
  tracking_start(options, start.q, start.dq);
  detail::run_plant_loop(detail::analytic_reference(options.reference), steps, options.dt, std::move(start), plant_run);
  finish_run(state, steps, run);
  return run;
}

double steady_gap_closed(const JointErrors& nominal, const JointErrors& gp, const JointErrors& true_model) {
  const double gap = nominal.steady_rms - true_model.steady_rms;
  return gap != 0.0 ? (nominal.steady_rms - gp.steady_rms) / gap : 0.0;
}

double gap_closed_after_change(const JointErrors& nominal, const JointErrors& gp, const JointErrors& true_model) {
  const double gap = nominal.settled_rms - true_model.settled_rms;
  return gap != 0.0 ? (nominal.settled_rms - gp.settled_rms) / gap : 0.0;
}

Eigen::MatrixXd segment_rms(const TrackingRun& run, const std::vector<double>& starts) {
  const Eigen::Index joints = static_cast<Eigen::Index>(run.joints.size()), segments = static_cast<Eigen::Index>(starts.size());
  Eigen::MatrixXd squared = Eigen::MatrixXd::Zero(segments, joints);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(segments);
  Eigen::Index segment = 0;
  for (Eigen::Index k = 0; k < run.trace.rows(); ++k) {
    const double t = run.trace(k, 0);
    while (segment + 1 < segments && t >= starts[static_cast<std::size_t>(segment + 1)]) ++segment;
    if (segments == 0 || t < starts.front()) continue;
    for (Eigen::Index j = 0; j < joints; ++j) {
      const double e = run.trace(k, 1 + 5 * j) - run.trace(k, 2 + 5 * j);  // q_des - q
      squared(segment, j) += e * e;
    }
    count[segment] += 1.0;
  }
  for (Eigen::Index i = 0; i < segments; ++i) {
    squared.row(i) = count[i] > 0.0 ? (squared.row(i) / count[i]).cwiseSqrt().eval() : Eigen::RowVectorXd::Zero(joints).eval();
  }
  return squared;
}

Eigen::MatrixXd gap_closed_by_segment(const TrackingRun& nominal, const TrackingRun& gp, const TrackingRun& true_model,
                                      const std::vector<double>& starts) {
  const Eigen::MatrixXd a = segment_rms(nominal, starts), b = segment_rms(gp, starts), floor = segment_rms(true_model, starts);
  Eigen::MatrixXd closed(a.rows(), a.cols());
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      const double gap = a(i, j) - floor(i, j);
      closed(i, j) = gap != 0.0 ? (a(i, j) - b(i, j)) / gap : 0.0;
    }
  }
  return closed;
}

}  // namespace gpcomp::sim
