// Closed-loop tracking with a computed-torque controller, with and without a learned residual.
//
// At each control step k (t_k = k dt, state q_k, dq_k, reference q_d, dq_d, ddq_d):
//
//   v     = ddq_d + kd (dq_d - dq) + kp (q_d - q)                 commanded acceleration
//   tau   = nominal.inverse_dynamics(q, dq, v)                     nominal:    the model alone
//         + w(x) d_hat(x)                                          gp:         plus the residual
//   tau   = plant.inverse_dynamics(q, dq, v)                       true_model: the floor
//
// held over dt (pendulum: one semi-implicit Euler step; planar2: integrate_planar2's substeps).
// The residual model is asked at x = (q, dq, a) with a = v (query_commanded, matching the
// `consistent` labels) or a = ddq_d (query_desired, as the design notes do with their labels).
// The weight w is 1 for CompensationPolicy::full; for ::confidence it is
//
//   w = clamp(1 - var(x) / prior_var(x), 0, 1)
//
// per joint, with var the GP's latent predictive variance and prior_var = k(x, x) its prior
// variance (both in user units): the share of the prior uncertainty the data have explained. Near
// the training data w -> 1; far from them var -> prior_var and the compensation fades out, back
// to the nominal controller, instead of extrapolating a mean that has reverted to the GP's
// constant.
//
// Uncertainty-scheduled gains (TrackingOptions::schedule, after Beckers, Kulic & Hirche,
// Automatica 2019): the same kp, kd for every joint, raised where the model is unsure,
//
//   rho  = max_j var_j / prior_var_j  (clamped to [0, 1]; of the previous step's query, so that
//          the gains do not depend on the acceleration they command)
//   kp   = kp_floor + (kp_ceiling - kp_floor) rho,    kd = kd_floor sqrt(kp / kp_floor)
//
// (the damping ratio stays the floor's; scheduled_gains), with kp's rise limited to `rate` per
// second: a bounded rate is what the Lyapunov argument for time-varying gains needs
// (tracking_certificate.hpp). Falls are not limited. A step where the model declines counts as
// rho = 1.
//
// A changing plant (TrackingOptions::payload_change): from time T on, the true plant carries an
// extra point mass at the tool (the pendulum's bob, planar2's tip), which the nominal model and a
// frozen GP do not know. An online model learns it: after every step the loop hands the learner
// the consistent label of that step, x = (q, dq, ddq) with ddq the plant's realised acceleration
// under the applied torque, and residual = tau - nominal.inverse_dynamics(q, dq, ddq).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/sim/dataset_generation.hpp"
#include "gpcomp/sim/trajectory.hpp"

namespace gpcomp::sim {

// A residual model as the controller sees it. x has 3 n entries (q, dq, a) for n joints; fills
// mean, latent variance and prior variance (n each, user units). Returns false when it cannot
// predict; the controller then adds nothing. Called once per control step.
using ResidualModel = std::function<bool(const Eigen::VectorXd& x, Eigen::VectorXd& mean,
                                         Eigen::VectorXd& variance, Eigen::VectorXd& prior_variance)>;

// Called once per control step, after the plant step, with the step's consistent label (above).
using ResidualLearner = std::function<void(const Eigen::VectorXd& x, const Eigen::VectorXd& residual)>;

enum class Controller { nominal, gp, true_model };
enum class CompensationPolicy { full, confidence };
enum class ResidualQuery { commanded, desired };

const char* controller_name(Controller c) noexcept;
const char* policy_name(CompensationPolicy p) noexcept;

// The share of the prior variance the data have not explained, clamp(var / prior_var, 0, 1), and
// the weight w of a policy: 1 (full) or 1 - that share (confidence).
double unexplained_share(double variance, double prior_variance) noexcept;
double compensation_weight(CompensationPolicy policy, double variance, double prior_variance) noexcept;

struct TrackingOptions {
  SimulatedPlant plant = SimulatedPlant::pendulum;
  MultiSineTrajectory reference;
  double duration = 3.0;          // [s]
  double dt = 0.002;              // [s], the control period
  PdGains gains{80.0, 20.0};
  double steady_after = 1.0;      // [s]: steady-state RMS over t >= steady_after
  CompensationPolicy policy = CompensationPolicy::full;
  ResidualQuery query = ResidualQuery::commanded;
  // The controller's nominal model; empty: the analytic one (the true model stays analytic).
  InverseDynamics nominal;
  // From `time` on, `mass` kg more at the tool; time < 0: no change.
  struct PayloadChange {
    double time = -1.0;  // [s]
    double mass = 0.0;   // [kg]
  } payload_change;
  double settle_time = 2.0;  // [s]: JointErrors::after_change_rms covers [T, T + settle_time)
  // Uncertainty-scheduled gains (gp controller, a model with variances); enabled = false: `gains`.
  struct GainSchedule {
    bool enabled = false;
    PdGains floor{100.0, 20.0};
    double kp_ceiling = 400.0;
    double rate = 600.0;  // [1/s^3]: the most kp may rise per second (check_gain_schedule)
  } schedule;
  // The bound delta >= |d(x) - d_hat(x)|_2 at a step, from the query x, the model's mean, latent
  // variance and the weight applied (runtime/error_bound.hpp), and whether x lies in the bound's
  // domain; empty: TrackingRun::delta stays empty.
  struct BoundAtStep {
    double delta = 0.0;
    bool in_domain = true;
  };
  std::function<BoundAtStep(const Eigen::VectorXd& x, const Eigen::VectorXd& mean, const Eigen::VectorXd& variance,
                            const Eigen::VectorXd& weight)>
      error_bound;
};

// kp and kd of the schedule at kp (kd keeps the floor's damping ratio).
PdGains scheduled_gains(const TrackingOptions::GainSchedule& schedule, double kp);

// The design notes' pendulum test: q_d = 0.3 sin t for 3 s at dt = 0.002, kp = 80, kd = 20,
// from rest. `amplitude` scales the reference (0.3 by default) to leave the training region.
TrackingOptions pendulum_tracking(double amplitude = 0.3);
// planar2 along a multi-sine unlike its training excitation (other frequencies and phases, the same
// workspace): 10 s at dt = 0.002 (500 Hz), kp = 100, kd = 20, starting on the reference.
// `amplitude_scale` scales the sines around the offsets.
TrackingOptions planar2_tracking(double amplitude_scale = 1.0);
MultiSineTrajectory planar2_test_trajectory(double amplitude_scale = 1.0);

struct JointErrors {
  double rms = 0.0;         // of q_d - q over the whole run [rad]
  double max = 0.0;         // largest |q_d - q|
  double final = 0.0;       // |q_d - q| at the last step
  double steady_rms = 0.0;  // RMS over t >= steady_after
  // With a payload change at T (0 without): RMS over [T, T + settle_time) and over [T + settle_time, end].
  double after_change_rms = 0.0;
  double settled_rms = 0.0;
};

struct TrackingRun {
  Controller controller = Controller::nominal;
  std::vector<JointErrors> joints;
  // One row per step: t, then per joint q_d, q, tau, d_hat (applied), w.
  std::vector<std::string> trace_columns;
  Eigen::MatrixXd trace;
  std::vector<double> model_seconds;  // time spent in the residual model per step (gp only), learner included
  int model_failures = 0;             // steps where the model declined to predict
  // Per step k: the state (q, dq) as a row (n = joints: 2 n columns), |e|_2 and |de|_2, the gains
  // applied, and delta (options.error_bound; empty without it, NaN where the model declined).
  Eigen::MatrixXd states;
  std::vector<double> error_norm, velocity_error_norm, kp, kd, delta;
  int outside_bound_domain = 0;  // steps whose query lay outside the bound's domain
  // The feedback torque tau_fb = nominal(q, dq, v) - nominal(q, dq, ddq_d) = M0 (kd de + kp e):
  // sqrt of the mean of |tau_fb|_2^2 over the run, and per joint the peak |tau_fb| and peak |tau|.
  double feedback_rms = 0.0;
  std::vector<double> feedback_peak, torque_peak;
};

// Where the loop starts: the pendulum at rest (the design notes' test), planar2 on its reference.
void tracking_start(const TrackingOptions& options, Eigen::VectorXd& q, Eigen::VectorXd& dq);

// The controller's nominal inverse dynamics: options.nominal, or the plant's analytic nominal model.
InverseDynamics nominal_inverse_dynamics(const TrackingOptions& options);
// The simulated plant's (with the payload change's mass when `changed`).
InverseDynamics true_inverse_dynamics(const TrackingOptions& options, bool changed = false);

// Throws gpcomp::Error(usage) if controller == gp and model is empty. learner (gp only): an online
// model's update, called after every step.
TrackingRun simulate_tracking(const TrackingOptions& options, Controller controller, const ResidualModel& model = {},
                              const ResidualLearner& learner = {});

// (rms_nominal - rms_gp) / (rms_nominal - rms_true) of the steady-state RMS, per joint.
double steady_gap_closed(const JointErrors& nominal, const JointErrors& gp, const JointErrors& true_model);
// The same share of the settled RMS after a payload change, over [T + settle_time, end].
double gap_closed_after_change(const JointErrors& nominal, const JointErrors& gp, const JointErrors& true_model);

// RMS of q_d - q per joint over each segment [starts[i], starts[i + 1]) of the run (the last to
// its end), from its trace: segments x joints. starts: increasing, the first 0 (an
// AmplitudeSchedule's).
Eigen::MatrixXd segment_rms(const TrackingRun& run, const std::vector<double>& starts);
// (rms_nominal - rms_gp) / (rms_nominal - rms_true) of each segment's RMS: segments x joints.
Eigen::MatrixXd gap_closed_by_segment(const TrackingRun& nominal, const TrackingRun& gp, const TrackingRun& true_model,
                                      const std::vector<double>& starts);

}  // namespace gpcomp::sim
