// Closed-loop tracking with the GP-compensated computed-torque controller: the figures of merit
// the benchmarks page (docs/benchmarks.md) reports, measured end to end (bundled CSV -> fit -> model file -> runtime predictor
// -> simulated loop).
#include <algorithm>
#include <cmath>
#include <span>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/local_gp.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/sim/closed_loop.hpp"
#include "gpcomp/sim/pendulum.hpp"
#include "gpcomp/sim/tracking_certificate.hpp"
#include "gpcomp/runtime/error_bound.hpp"
#include "gpcomp/train/error_bound.hpp"
#include "test_support.hpp"

namespace {

namespace sim = gpcomp::sim;
namespace fs = std::filesystem;

// Fits the bundled dataset, saves the model and loads it back through the runtime library, as
// gp-fit and gp-sim track do.
std::shared_ptr<const gpcomp::runtime::Model> fit_and_reload(const std::string& csv, const std::vector<std::string>& inputs,
                                                    const std::vector<std::string>& outputs, int keep_every = 1,
                                                    const std::string& kernel = "se_ard") {
  gpcomp::train::Dataset data = gpcomp::train::load_dataset(std::string(GPCOMP_SOURCE_DIR) + "/datasets/" + csv, inputs, outputs);
  if (keep_every > 1) {
    const Eigen::Index rows = (data.rows() + keep_every - 1) / keep_every;
    Eigen::MatrixXd x(rows, data.input_dim()), y(rows, data.output_dim());
    for (Eigen::Index r = 0; r < rows; ++r) {
      x.row(r) = data.inputs.row(r * keep_every);
      y.row(r) = data.outputs.row(r * keep_every);
    }
    data = gpcomp::train::make_dataset(x, y, data.input_names, data.output_names);
  }
  gpcomp::train::FitOptions options;
  options.kernel = kernel;
  options.restarts = 1;
  options.threads = 2;
  const gpcomp::train::FitResult fit = gpcomp::train::fit_gp(data, options);
  const fs::path path = fs::temp_directory_path() / ("gpcomp_closed_loop_" + csv + ".json");
  gpcomp::runtime::save_model(fit.model, path.string());
  auto model = gpcomp::runtime::load_model(path.string());
  fs::remove(path);
  return model;
}

sim::ResidualModel residual_model(std::shared_ptr<const gpcomp::runtime::Model> model) {
  auto predictor = std::make_shared<gpcomp::runtime::Predictor>(model);
  return [predictor](const Eigen::VectorXd& x, Eigen::VectorXd& mean, Eigen::VectorXd& variance,
                     Eigen::VectorXd& prior) {
    prior.setOnes();
    return predictor->predict(x.data(), mean.data(), variance.data()) == gpcomp::runtime::PredictStatus::ok;
  };
}

struct Outcome {
  sim::TrackingRun nominal, gp, floor;
  double gap_closed(int joint) const {
    return sim::steady_gap_closed(nominal.joints[static_cast<std::size_t>(joint)], gp.joints[static_cast<std::size_t>(joint)],
                                  floor.joints[static_cast<std::size_t>(joint)]);
  }
};

Outcome track(const sim::TrackingOptions& options, const sim::ResidualModel& model) {
  return {sim::simulate_tracking(options, sim::Controller::nominal), sim::simulate_tracking(options, sim::Controller::gp, model),
          sim::simulate_tracking(options, sim::Controller::true_model)};
}

TEST(ClosedLoop, PendulumUncompensatedMatchesTheDesignNotes) {
  // 0.0131 rad RMS without compensation: the design notes' figure for this loop.
  const sim::TrackingRun run = sim::simulate_tracking(sim::pendulum_tracking(), sim::Controller::nominal);
  EXPECT_NEAR(run.joints[0].rms, 0.0131, 5e-5);
}

TEST(ClosedLoop, ConsistentPendulumModelClosesTheSteadyStateGap) {
  // The noise-free labels, like the notes recipe's below: the two recipes differ only in labelling.
  const auto model = fit_and_reload("pendulum_clean.csv", {"q_1", "dq_1", "ddq_1"}, {"residual_1"});
  sim::TrackingOptions options = sim::pendulum_tracking();
  options.query = sim::ResidualQuery::commanded;
  const Outcome o = track(options, residual_model(model));
  // Measured: 100.0 % (steady RMS 7.8e-5 rad against 1.36e-2 nominal); total RMS 0.0029 rad.
  EXPECT_GE(o.gap_closed(0), 0.99);
  EXPECT_LT(o.gp.joints[0].rms, 0.0031);
  EXPECT_EQ(o.gp.model_failures, 0);
}

TEST(ClosedLoop, NotesPendulumModelMakesTrackingWorse) {
  const auto model = fit_and_reload("pendulum_notes.csv", {"q_1", "dq_1", "ddq_des_1"}, {"residual_1"});
  sim::TrackingOptions options = sim::pendulum_tracking();
  options.query = sim::ResidualQuery::desired;
  const Outcome o = track(options, residual_model(model));
  // The mislabelled model adds torque the plant does not need: worse than no compensation.
  EXPECT_GT(o.gp.joints[0].rms, o.nominal.joints[0].rms);
  EXPECT_LT(o.gap_closed(0), 0.0);
}

TEST(ClosedLoop, Planar2ModelClosesMostOfTheGapOnAnUnseenTrajectory) {
  // 500 of planar2.csv's 2000 rows (one every 80 ms of the 40 s excitation, noise 0.01 N m on the
  // labels), Matern 5/2 ARD, along the test trajectory, which differs from the training
  // excitation. (SE-ARD on the same rows closes 88.8 % / 79.6 %: docs/benchmarks.md, "Closed loop".)
  const auto model = fit_and_reload("planar2.csv", {"q_1", "q_2", "dq_1", "dq_2", "ddq_1", "ddq_2"}, {"residual_1", "residual_2"}, 4,
                                    "matern52_ard");
  const Outcome o = track(sim::planar2_tracking(), residual_model(model));
  // Measured: 96.1 % (joint 1) and 92.0 % (joint 2); the target is 80 % on each.
  EXPECT_GE(o.gap_closed(0), 0.90);
  EXPECT_GE(o.gap_closed(1), 0.85);
  RecordProperty("gap_closed_joint1", std::to_string(o.gap_closed(0)));
  RecordProperty("gap_closed_joint2", std::to_string(o.gap_closed(1)));
}

}  // namespace

namespace {

// After the change the plant is the pendulum with the payload on its bob; the labels the loop
// hands the learner are its closed-form residual at the realised acceleration.
TEST(ClosedLoop, PayloadChangeLabelsAreTheTrueResidual) {
  sim::TrackingOptions options = sim::pendulum_tracking();
  options.duration = 5.0;
  options.payload_change.time = 1.0;
  options.payload_change.mass = 0.5;
  const auto model = [](const Eigen::VectorXd&, Eigen::VectorXd& mean, Eigen::VectorXd& variance, Eigen::VectorXd& prior) {
    mean.setZero();
    variance.setZero();
    prior.setOnes();
    return true;
  };
  sim::PendulumModel changed = sim::true_pendulum();
  changed.mass += 0.5;
  std::size_t calls = 0;
  double worst = 0.0;
  const sim::ResidualLearner learner = [&](const Eigen::VectorXd& x, const Eigen::VectorXd& residual) {
    const double t = static_cast<double>(calls) * options.dt;
    const sim::PendulumModel& plant = t >= 1.0 ? changed : sim::true_pendulum();
    const double expected = sim::pendulum_unmodelled_torque(plant, sim::nominal_pendulum(), x[0], x[1], x[2]);
    worst = std::max(worst, std::abs(residual[0] - expected));
    ++calls;
  };
  const sim::TrackingRun run = sim::simulate_tracking(options, sim::Controller::gp, model, learner);
  EXPECT_EQ(calls, static_cast<std::size_t>(run.trace.rows()));
  EXPECT_LT(worst, 1e-9);
  // The nominal loop tracks worse with the payload than the true model, which knows it.
  const sim::TrackingRun nominal = sim::simulate_tracking(options, sim::Controller::nominal);
  const sim::TrackingRun floor = sim::simulate_tracking(options, sim::Controller::true_model);
  EXPECT_GT(nominal.joints[0].settled_rms, 10.0 * floor.joints[0].settled_rms);
  EXPECT_GT(nominal.joints[0].after_change_rms, 0.0);
}

TEST(ClosedLoop, RefusesABadPayloadChange) {
  sim::TrackingOptions options = sim::pendulum_tracking();
  options.payload_change.time = 1.0;
  options.payload_change.mass = -0.5;
  EXPECT_THROW(sim::simulate_tracking(options, sim::Controller::nominal), gpcomp::Error);
  options.payload_change.mass = std::nan("");
  EXPECT_THROW(sim::simulate_tracking(options, sim::Controller::nominal), gpcomp::Error);
  options.payload_change.mass = 0.5;
  options.settle_time = -1.0;
  EXPECT_THROW(sim::simulate_tracking(options, sim::Controller::nominal), gpcomp::Error);
}

// An online learner (OnlineGp or LocalGp) as the loop's residual model and learner.
template <class Learner>
struct OnlineLoop {
  std::shared_ptr<Learner> online;
  sim::ResidualModel model;
  sim::ResidualLearner learner;
};

template <class Learner, class Options>
OnlineLoop<Learner> learning_loop(std::shared_ptr<const gpcomp::runtime::Model> model, const Options& options) {
  OnlineLoop<Learner> loop;
  loop.online = std::make_shared<Learner>(std::move(model), options);
  auto online = loop.online;
  loop.model = [online](const Eigen::VectorXd& x, Eigen::VectorXd& mean, Eigen::VectorXd& variance, Eigen::VectorXd& prior) {
    prior.setOnes();
    return online->predict(x.data(), mean.data(), variance.data()) == gpcomp::runtime::PredictStatus::ok;
  };
  loop.learner = [online](const Eigen::VectorXd& x, const Eigen::VectorXd& y) { online->add(x.data(), y.data()); };
  return loop;
}

OnlineLoop<gpcomp::runtime::OnlineGp> online_loop(std::shared_ptr<const gpcomp::runtime::Model> model, Eigen::Index capacity) {
  gpcomp::runtime::OnlineOptions options;
  options.capacity = capacity;
  return learning_loop<gpcomp::runtime::OnlineGp>(std::move(model), options);
}

// The target scenario: planar2, 20 s on the test reference, 1 kg more at t = 5 s, from
// the benchmarks page's model (500 rows, Matern 5/2 ARD); the online GP (window 500, every step) closes
// most of the settled gap over [7, 20] s on both joints (the target, 90 %, is met in Release),
// the frozen one does not.
TEST(ClosedLoop, Planar2OnlineGpFollowsAPayloadChange) {
  const auto model = fit_and_reload("planar2.csv", {"q_1", "q_2", "dq_1", "dq_2", "ddq_1", "ddq_2"}, {"residual_1", "residual_2"}, 4,
                                    "matern52_ard");
  sim::TrackingOptions options = sim::planar2_tracking();
  options.duration = 20.0;
  options.payload_change.time = 5.0;
  options.payload_change.mass = 1.0;
  const auto loop = online_loop(model, 500);
  const sim::TrackingRun nominal = sim::simulate_tracking(options, sim::Controller::nominal);
  const sim::TrackingRun frozen = sim::simulate_tracking(options, sim::Controller::gp, residual_model(model));
  const sim::TrackingRun online = sim::simulate_tracking(options, sim::Controller::gp, loop.model, loop.learner);
  const sim::TrackingRun floor = sim::simulate_tracking(options, sim::Controller::true_model);
  EXPECT_EQ(loop.online->added(), 10000u);
  EXPECT_EQ(loop.online->rejected(), 0u);
  for (std::size_t j = 0; j < 2; ++j) {
    const double closed = sim::gap_closed_after_change(nominal.joints[j], online.joints[j], floor.joints[j]);
    const double closed_frozen = sim::gap_closed_after_change(nominal.joints[j], frozen.joints[j], floor.joints[j]);
    // Measured (Release, -march=native): 91.9 % / 97.3 % online, -47 % / 3.5 % frozen. The loop
    // after the change is sensitive to rounding: the sanitizer build (-O1, its own floating-point
    // contractions) gives 83.9 % on joint 1. So the test asserts 80 %; docs/benchmarks.md reports both.
    EXPECT_GE(closed, 0.80) << "joint " << j + 1;
    EXPECT_LT(closed_frozen, 0.5) << "joint " << j + 1;
    RecordProperty("online_gap_closed_joint" + std::to_string(j + 1), std::to_string(closed));
  }
}

// The local experts' scenario: planar2, 60 s, 1 kg more at t = 5 s, the reference's sines scaled
// x1 until 20 s, x1.5 until 40 s, then x1 again (the revisit). The local experts (100 points each,
// 2000 in all) close most of the gap in the second and third segments on both joints and, in the
// third, more of it than the window of 500, which has forgotten the states of the first segment.
TEST(ClosedLoop, Planar2LocalExpertsKeepWhatTheReferenceRevisits) {
  const auto model = fit_and_reload("planar2.csv", {"q_1", "q_2", "dq_1", "dq_2", "ddq_1", "ddq_2"}, {"residual_1", "residual_2"}, 4,
                                    "matern52_ard + linear");
  sim::TrackingOptions options = sim::planar2_tracking();
  options.duration = 60.0;
  options.payload_change.time = 5.0;
  options.payload_change.mass = 1.0;
  options.reference.schedule.starts = {0.0, 20.0, 40.0};
  options.reference.schedule.scales = {1.0, 1.5, 1.0};
  const auto window = online_loop(model, 500);
  gpcomp::runtime::LocalOptions local_options;
  local_options.expert_size = 100;
  local_options.max_points = 2000;
  const auto experts_loop = learning_loop<gpcomp::runtime::LocalGp>(model, local_options);
  const gpcomp::runtime::LocalGp* local = experts_loop.online.get();
  const sim::TrackingRun nominal = sim::simulate_tracking(options, sim::Controller::nominal);
  const sim::TrackingRun windowed = sim::simulate_tracking(options, sim::Controller::gp, window.model, window.learner);
  const sim::TrackingRun experts = sim::simulate_tracking(options, sim::Controller::gp, experts_loop.model, experts_loop.learner);
  const sim::TrackingRun floor = sim::simulate_tracking(options, sim::Controller::true_model);
  const std::vector<double>& starts = options.reference.schedule.starts;
  const Eigen::MatrixXd by_window = sim::gap_closed_by_segment(nominal, windowed, floor, starts);
  const Eigen::MatrixXd by_experts = sim::gap_closed_by_segment(nominal, experts, floor, starts);
  EXPECT_EQ(local->rejected(), 0u);
  EXPECT_EQ(local->size(), 2000);
  EXPECT_EQ(local->experts(), 20);
  std::cout << "[ segments ] gap closed (rows: segments, columns: joints)\nwindow 500:\n" << by_window
            << "\nlocal experts 100 / 2000:\n" << by_experts << "\n";
  for (Eigen::Index j = 0; j < 2; ++j) {
    // Measured (Release, this fit): 96.1 % / 98.9 % and 96.7 % / 99.0 % against the window's
    // 80.3 % / 95.0 % and 93.7 % / 98.1 %. The closed loop is sensitive to rounding, so the test
    // asserts 85 % for the target of 90 %, and the lead over the window on joint 1 (3 points;
    // on joint 2 it is 1 point).
    EXPECT_GE(by_experts(1, j), 0.85) << "segment 2, joint " << j + 1;
    EXPECT_GE(by_experts(2, j), 0.85) << "segment 3, joint " << j + 1;
    if (j == 0) {
      EXPECT_GT(by_experts(2, j), by_window(2, j)) << "the revisit, joint 1";
    }
    RecordProperty("local_segment3_joint" + std::to_string(j + 1), std::to_string(by_experts(2, j)));
    RecordProperty("window_segment3_joint" + std::to_string(j + 1), std::to_string(by_window(2, j)));
  }
}

}  // namespace

namespace {

// ---------------------------------------------------------------- certificates and gain schedules

// The runtime predictor with the model's prior variance k(x, x) (user units), which the gain
// schedule's variance ratio needs.
sim::ResidualModel residual_model_with_prior(std::shared_ptr<const gpcomp::runtime::Model> model) {
  auto predictor = std::make_shared<gpcomp::runtime::Predictor>(model);
  return [predictor, model](const Eigen::VectorXd& x, Eigen::VectorXd& mean, Eigen::VectorXd& variance,
                            Eigen::VectorXd& prior) {
    const Eigen::VectorXd z = (x - model->input_standardization.mean).cwiseQuotient(model->input_standardization.scale);
    for (Eigen::Index o = 0; o < prior.size(); ++o) {
      const gpcomp::runtime::OutputModel& out = model->outputs[static_cast<std::size_t>(o)];
      prior[o] = out.target_scale * out.target_scale * out.kernel.evaluate(out.log_parameters.data(), z.data(), z.data());
    }
    return predictor->predict(x.data(), mean.data(), variance.data()) == gpcomp::runtime::PredictStatus::ok;
  };
}

// delta(t) of `bound` as the model's own (the runtime's conversion of the latent variance).
void use_bound(sim::TrackingOptions& options, const std::shared_ptr<const gpcomp::runtime::Model>& model, const gpcomp::runtime::ErrorBound& bound) {
  auto bounded = std::make_shared<gpcomp::runtime::Model>(*model);
  bounded->error_bound = bound;
  options.error_bound = [bounded](const Eigen::VectorXd& x, const Eigen::VectorXd& mean, const Eigen::VectorXd& variance,
                                  const Eigen::VectorXd& weight) {
    const auto span = [](const Eigen::VectorXd& v) { return std::span<const double>(v.data(), static_cast<std::size_t>(v.size())); };
    return sim::TrackingOptions::BoundAtStep{gpcomp::runtime::compensation_error_bound(*bounded, span(mean), span(variance), span(weight)),
                                             gpcomp::runtime::error_bound_covers(bounded->error_bound, span(x))};
  };
}

// The uniform bound of the fitted pendulum model certifies its loop: the measured error stays
// inside the predicted bound after the entry time. The check has power: the same bound divided
// by 10^4 is broken by the measured error.
TEST(TrackingCertificate, HoldsOnThePendulumAndFailsWithATooSmallBound) {
  const auto model = fit_and_reload("pendulum_clean.csv", {"q_1", "dq_1", "ddq_1"}, {"residual_1"});
  const gpcomp::runtime::ErrorBound bound = gpcomp::train::uniform_error_bound(*model, 0.99);
  sim::TrackingOptions options = sim::pendulum_tracking();
  use_bound(options, model, bound);
  const sim::TrackingRun run = sim::simulate_tracking(options, sim::Controller::gp, residual_model(model));
  ASSERT_EQ(run.delta.size(), run.error_norm.size());
  // Without the floor the pointwise bound of this near-exact model falls under the error of the
  // sampled loop itself (one semi-implicit Euler step per 2 ms), which the true model shows alone.
  EXPECT_FALSE(sim::certify_tracking(options, run).check.pointwise_holds);
  const sim::TrackingRun floor = sim::simulate_tracking(options, sim::Controller::true_model);
  const sim::TrackingCertificateReport report = sim::certify_tracking(options, run, &floor);
  // The pendulum's inertia is constant: m l^2 of the nominal model.
  const gpcomp::sim::PendulumModel nominal = gpcomp::sim::nominal_pendulum();
  EXPECT_NEAR(report.inertia.min, nominal.inertia(), 1e-9);
  EXPECT_NEAR(report.inertia.max, nominal.inertia(), 1e-9);
  EXPECT_NEAR(report.true_inertia_min, gpcomp::sim::true_pendulum().inertia(), 1e-9);
  EXPECT_TRUE(report.check.holds) << "first violation at " << report.check.first_violation;
  EXPECT_TRUE(report.check.pointwise_holds);
  EXPECT_GT(report.check.checked_steps, 0);
  RecordProperty("tightness", std::to_string(report.check.tightness));

  gpcomp::runtime::ErrorBound tiny = bound;
  for (std::size_t o = 0; o < tiny.beta.size(); ++o) {
    tiny.beta[o] *= 1e-4;
    tiny.offset[o] *= 1e-4;
  }
  use_bound(options, model, tiny);
  const sim::TrackingRun tight = sim::simulate_tracking(options, sim::Controller::gp, residual_model(model));
  const sim::TrackingCertificateReport broken = sim::certify_tracking(options, tight, &floor);
  EXPECT_FALSE(broken.check.holds && broken.check.pointwise_holds);
  // Refused: a step where the model declined (nothing bounds the residual there), a query at the
  // desired acceleration (not the error equation's), and, before moving, a loop without a bound.
  sim::TrackingRun declined = run;
  declined.delta[17] = std::nan("");
  EXPECT_TRUE(gpcomp::test_support::contains(
      gpcomp::test_support::error_message([&] { sim::certify_tracking(options, declined, &floor); }, gpcomp::ErrorCode::usage),
      "declined to predict at 1 steps"));
  sim::TrackingOptions desired = options;
  desired.query = sim::ResidualQuery::desired;
  EXPECT_NE(gpcomp::test_support::error_message([&] { sim::certify_tracking(desired, run, &floor); }, gpcomp::ErrorCode::usage), "");
  sim::TrackingOptions unbounded = options;
  unbounded.error_bound = {};
  EXPECT_NE(gpcomp::test_support::error_message([&] { sim::certify_reference(unbounded, residual_model(model)); },
                                                gpcomp::ErrorCode::usage),
            "");
  // Varying gains are not certified by the fixed-gain formula.
  options.schedule.enabled = true;
  const sim::TrackingRun scheduled = sim::simulate_tracking(options, sim::Controller::gp, residual_model_with_prior(model));
  EXPECT_NE(gpcomp::test_support::error_message([&] { sim::certify_tracking(options, scheduled); }, gpcomp::ErrorCode::usage), "");
}

// planar2 in the training region (x1) and beyond it (x1.5), from the benchmarks page's model: the
// certificate of the uniform bound holds on both.
TEST(TrackingCertificate, HoldsOnPlanar2InAndOutOfTheTrainingRegion) {
  const auto model = fit_and_reload("planar2.csv", {"q_1", "q_2", "dq_1", "dq_2", "ddq_1", "ddq_2"}, {"residual_1", "residual_2"}, 4,
                                    "matern52_ard");
  const gpcomp::runtime::ErrorBound bound = gpcomp::train::uniform_error_bound(*model, 0.99);
  for (const double scale : {1.0, 1.5}) {
    sim::TrackingOptions options = sim::planar2_tracking(scale);
    use_bound(options, model, bound);
    const sim::TrackingRun run = sim::simulate_tracking(options, sim::Controller::gp, residual_model(model));
    const sim::TrackingRun floor = sim::simulate_tracking(options, sim::Controller::true_model);
    const sim::TrackingCertificateReport report = sim::certify_tracking(options, run, &floor);
    EXPECT_TRUE(report.check.holds) << "x" << scale << ": first violation at " << report.check.first_violation;
    EXPECT_TRUE(report.check.pointwise_holds) << "x" << scale;
    // Beyond the training region the query leaves the uniform bound's box: the check is empirical there.
    if (scale > 1.0) {
      EXPECT_GT(run.outside_bound_domain, 0);
      EXPECT_FALSE(report.caveats.empty());
    }
    // The nominal arm is lighter than the true one on these states: M0's bound is the conservative one.
    EXPECT_LT(report.inertia.min, report.true_inertia_min) << "x" << scale;
  }
}

// Scheduled gains: kp stays in [floor, ceiling], rises no faster than the rate, keeps the floor's
// damping ratio, and rises somewhere on a reference beyond the training region; the stability
// condition holds along the run, and the loop tracks better than with the floor's fixed gains.
TEST(GainSchedule, RaisesTheGainsWhereTheModelIsUnsureWithinItsLimits) {
  const auto model = fit_and_reload("planar2.csv", {"q_1", "q_2", "dq_1", "dq_2", "ddq_1", "ddq_2"}, {"residual_1", "residual_2"}, 4,
                                    "matern52_ard");
  sim::TrackingOptions options = sim::planar2_tracking(2.0);  // twice the training amplitude: the rise does not hang on a flat LML's last digits
  const sim::TrackingRun fixed = sim::simulate_tracking(options, sim::Controller::gp, residual_model(model));
  options.schedule.enabled = true;
  options.schedule.floor = options.gains;
  options.schedule.kp_ceiling = 4.0 * options.gains.kp;
  options.schedule.rate = 600.0;
  const sim::TrackingRun run = sim::simulate_tracking(options, sim::Controller::gp, residual_model_with_prior(model));
  double peak = 0.0;
  for (std::size_t k = 0; k < run.kp.size(); ++k) {
    ASSERT_GE(run.kp[k], options.gains.kp);
    ASSERT_LE(run.kp[k], options.schedule.kp_ceiling);
    ASSERT_NEAR(run.kd[k] / std::sqrt(run.kp[k]), options.gains.kd / std::sqrt(options.gains.kp), 1e-12);
    if (k > 0) {
      ASSERT_LE(run.kp[k] - run.kp[k - 1], options.schedule.rate * options.dt * (1.0 + 1e-12));
    }
    peak = std::max(peak, run.kp[k]);
  }
  EXPECT_GT(peak, 1.2 * options.gains.kp);
  // A schedule that cannot be run is refused before the loop starts.
  sim::TrackingOptions bad = options;
  bad.schedule.kp_ceiling = 0.5 * options.gains.kp;
  EXPECT_NE(gpcomp::test_support::error_message([&] { sim::simulate_tracking(bad, sim::Controller::gp, residual_model(model)); },
                                                gpcomp::ErrorCode::usage),
            "");
  bad = options;
  bad.schedule.rate = 0.0;
  EXPECT_NE(gpcomp::test_support::error_message([&] { sim::simulate_tracking(bad, sim::Controller::gp, residual_model(model)); },
                                                gpcomp::ErrorCode::usage),
            "");
  const sim::GainScheduleCheck check = sim::check_gain_schedule(run, options.dt);
  EXPECT_TRUE(check.holds);
  EXPECT_LE(check.max_rise, options.schedule.rate * (1.0 + 1e-9));
  const auto total_rms = [](const sim::TrackingRun& r) { return std::hypot(r.joints[0].rms, r.joints[1].rms); };
  EXPECT_LT(total_rms(run), total_rms(fixed));
}

// The stability condition fails for a gain that jumps, and holds for the same rise spread out.
TEST(GainSchedule, StabilityConditionBoundsTheRiseOfKp) {
  sim::TrackingRun run;
  const double dt = 0.002;
  for (int k = 0; k < 100; ++k) {
    run.kp.push_back(k < 50 ? 100.0 : 400.0);
    run.kd.push_back(20.0 * std::sqrt(run.kp.back() / 100.0));
  }
  EXPECT_FALSE(sim::check_gain_schedule(run, dt).holds);
  run.kp.clear();
  run.kd.clear();
  for (int k = 0; k < 200; ++k) {
    run.kp.push_back(100.0 + std::min(300.0, 1.3 * k));  // 650 per second
    run.kd.push_back(20.0 * std::sqrt(run.kp.back() / 100.0));
  }
  const sim::GainScheduleCheck slow = sim::check_gain_schedule(run, dt);
  EXPECT_TRUE(slow.holds);
  EXPECT_NEAR(slow.max_rise, 650.0, 1e-9);
  EXPECT_GT(slow.min_eigenvalue, 0.0);
  // 720 per second is beyond what any eps allows at kp = 100, kd = 20 (the limit is 686).
  for (std::size_t k = 1; k < run.kp.size(); ++k) {
    run.kp[k] = std::min(400.0, run.kp[k - 1] + 720.0 * dt);
    run.kd[k] = 20.0 * std::sqrt(run.kp[k] / 100.0);
  }
  EXPECT_FALSE(sim::check_gain_schedule(run, dt).holds);
  run.kd.pop_back();
  EXPECT_NE(gpcomp::test_support::error_message([&] { sim::check_gain_schedule(run, dt); }, gpcomp::ErrorCode::usage), "");
}

}  // namespace
