// The options library: the settings' defaults agree with the typed options they fill, the text
// forms parse or are refused naming the setting, and library field names reach each front end in
// its own spelling.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gpcomp/options/fit_settings.hpp"
#include "gpcomp/options/parameter_values.hpp"
#include "gpcomp/options/residual_settings.hpp"
#include "gpcomp/options/setting_names.hpp"
#include "gpcomp/options/tracking_settings.hpp"
#include "gpcomp/runtime/error.hpp"
#include "test_support.hpp"

namespace {

using gpcomp::ErrorCode;
using gpcomp::options::FitSettings;
using gpcomp::test_support::contains;
using gpcomp::test_support::error_message;

std::string as_flags(const std::string& message) {
  return gpcomp::options::with_setting_names(message, [](const std::string& setting) {
    std::string flag = "--" + setting;
    for (char& c : flag) c = c == '_' ? '-' : c;
    return flag;
  });
}

std::string as_keywords(const std::string& message) {
  return gpcomp::options::with_setting_names(message, [](const std::string& setting) { return "<" + setting + ">"; });
}

TEST(FitSettings, DefaultsFillTheTypedOptionsLikeTheLibrarysOwn) {
  const gpcomp::train::FitOptions typed = gpcomp::options::to_fit_options(FitSettings{});
  const gpcomp::train::FitOptions library;
  EXPECT_EQ(typed.objective, library.objective);
  EXPECT_FALSE(typed.method.has_value());  // auto
  EXPECT_EQ(typed.inducing, library.inducing);
  EXPECT_EQ(typed.block_rows, library.block_rows);
  EXPECT_EQ(typed.optimizer.name, library.optimizer.name);
  EXPECT_EQ(typed.optimizer.max_iterations, library.optimizer.max_iterations);
  EXPECT_EQ(typed.basis, library.basis);
  EXPECT_EQ(typed.basis_prior.sd, 10.0);
  EXPECT_EQ(typed.restarts, 0);  // the data-driven start alone
  EXPECT_EQ(library.restarts, 0);
  EXPECT_EQ(typed.optimizer.name, "auto");
  EXPECT_EQ(gpcomp::options::CvSettings{}.fit.restarts, 0);
  EXPECT_EQ(gpcomp::options::CvSettings{}.fit.optimizer, "auto");
}

TEST(FitSettings, TextFormsParseIntoTheirFields) {
  FitSettings s;
  s.method = "vfe";
  s.bounds = "noise_variance=1e-6:1,signal_variance=0.1:10";
  s.prior = "noise_variance=gamma:2:1";
  s.init = "length_scale[0]=0.5";
  s.basis = "linear";
  s.basis_prior = "vague";
  const gpcomp::train::FitOptions o = gpcomp::options::to_fit_options(s);
  EXPECT_EQ(o.method, gpcomp::runtime::ModelMethod::vfe);
  EXPECT_EQ(o.bounds.at("signal_variance").upper, 10.0);
  EXPECT_EQ(o.bounds.at("noise_variance").lower, 1e-6);
  EXPECT_EQ(o.priors.at("noise_variance").describe(), gpcomp::train::parse_prior("gamma:2:1").describe());
  EXPECT_EQ(o.initial_values.at("length_scale[0]"), 0.5);
  EXPECT_EQ(o.basis, gpcomp::runtime::BasisFamily::linear);
  EXPECT_EQ(o.basis_prior.kind, gpcomp::train::BasisPrior::Kind::vague);
}

TEST(FitSettings, RefusalsNameTheSetting) {
  const auto refusal = [](FitSettings s, ErrorCode code) {
    return error_message([&] { gpcomp::options::to_fit_options(s); }, code);
  };
  FitSettings s;
  s.bounds = "noise_variance=1:0.1";
  EXPECT_TRUE(contains(refusal(s, ErrorCode::bad_parameter), "FitSettings::bounds noise_variance: need 0 < lo < hi"));
  s = {};
  s.prior = "noise_variance";
  EXPECT_TRUE(contains(refusal(s, ErrorCode::usage), "FitSettings::prior: expected name=value, got 'noise_variance'"));
  s = {};
  s.init = "noise_variance=x";
  EXPECT_TRUE(contains(refusal(s, ErrorCode::bad_parameter), "FitSettings::init noise_variance: 'x' is not a number"));
  s = {};
  s.basis = "rbd";
  EXPECT_TRUE(contains(refusal(s, ErrorCode::usage), "FitSettings::basis rbd needs FitSettings::urdf"));
  s = {};
  s.basis_share = "joints";
  EXPECT_TRUE(contains(refusal(s, ErrorCode::usage), "FitSettings::basis_share must be outputs or none, got 'joints'"));
  s = {};
  s.chain.gravity = {0.0, -9.81};
  EXPECT_TRUE(contains(refusal(s, ErrorCode::usage), "ChainSettings::gravity needs 3 values, got 2"));
  s = {};
  for (const char* bad : {"0", "-0.01", "learn:0", "learn:", "0.01x", "shared:", "share", "inf", "learn:shared:1"}) {
    s.coulomb_velocity = bad;
    EXPECT_TRUE(contains(refusal(s, ErrorCode::usage), "FitSettings::coulomb_velocity '" + std::string(bad) +
                                                           "' is not learn, learn:V0, shared, shared:V0 or a velocity V > 0"))
        << bad;
  }
  s = {};
  s.torque_offset = "joints";
  EXPECT_TRUE(contains(refusal(s, ErrorCode::usage), "FitSettings::torque_offset must be joint, run or none, got 'joints'"));
  s = {};
  s.urdf = "robot.urdf";
  EXPECT_TRUE(contains(refusal(s, ErrorCode::usage), "FitSettings::urdf belongs to FitSettings::basis rbd"));
  EXPECT_TRUE(contains(error_message([] { gpcomp::options::parse_initial_values("/nonexistent/init.json"); },
                                     ErrorCode::file_not_found),
                       "FitSettings::init /nonexistent/init.json: cannot open file"));
}

TEST(FitSettings, BasisInputsNameEveryJointsColumns) {
  const auto inputs = gpcomp::options::parse_basis_inputs("q=a,b;dq=c,d;ddq=e,f");
  EXPECT_EQ(inputs.q, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(inputs.ddq, (std::vector<std::string>{"e", "f"}));
  EXPECT_TRUE(contains(error_message([] { gpcomp::options::parse_basis_inputs("q=a;dq=b;q=c"); }, ErrorCode::usage),
                       "q is given twice"));
  EXPECT_TRUE(contains(error_message([] { gpcomp::options::parse_basis_inputs("q=a,,b;dq=c;ddq=d"); }, ErrorCode::usage),
                       "an empty column name in q"));
}

TEST(SettingNames, LibraryFieldsReachEachFrontEndInItsSpelling) {
  EXPECT_EQ(as_flags("FitOptions::optimizer.max_iterations must be at least 1."), "--max-iters must be at least 1.");
  EXPECT_EQ(as_flags("unknown hyperparameter 'foo' in FitOptions::priors"), "unknown hyperparameter 'foo' in --prior");
  EXPECT_EQ(as_flags("FitOptions::basis_prior.sd must be positive"), "--basis-prior must be positive");
  EXPECT_EQ(as_flags("FitOptions::rigid_body.torque_offset run needs the exact method"), "--torque-offset run needs the exact method");
  EXPECT_EQ(as_flags("CrossValidationOptions::with_loo and FitSettings::basis_share"), "--loo and --basis-share");
  EXPECT_EQ(as_keywords("FitOptions::initial_values, FitOptions::restarts."), "<init>, <restarts>.");
  EXPECT_EQ(as_flags("ResidualLogOptions::lowpass_hz and ResidualLogOptions::q; UrdfChainOptions::tip"),
            "--lowpass and --q; --tip");
  // A field without a setting, or a name that only starts like one, stays as written.
  EXPECT_EQ(as_flags("FitOptions::rigid_body.chain is empty"), "FitOptions::rigid_body.chain is empty");
  EXPECT_EQ(as_flags("FitOptions::basis_names"), "FitOptions::basis_names");
  EXPECT_EQ(as_flags("no field here"), "no field here");
  // A settings struct's fields are settings: any field, up to the first character not in a name.
  EXPECT_EQ(as_flags("ResidualSettings::max_gap, ChainSettings::gravity. CvSettings::folds"),
            "--max-gap, --gravity. --folds");
}

TEST(ResidualSettings, DefaultsAndTextFormsFillTheTypedOptions) {
  gpcomp::options::ResidualSettings s;
  s.q = {"a", "b"};
  s.tau = {"ta", "tb"};
  s.dt = 0.001;
  const gpcomp::dynamics::ResidualLogOptions defaults = gpcomp::options::to_residual_log_options(s);
  const gpcomp::dynamics::ResidualLogOptions library;
  EXPECT_EQ(defaults.differentiation.to_string(), library.differentiation.to_string());
  EXPECT_EQ(defaults.features, library.features);
  EXPECT_EQ(defaults.max_gap, library.max_gap);
  EXPECT_EQ(defaults.trim, library.trim);
  EXPECT_EQ(defaults.lowpass_hz, library.lowpass_hz);
  EXPECT_EQ(defaults.q, s.q);
  EXPECT_EQ(defaults.tau, s.tau);
  EXPECT_EQ(defaults.dt, 0.001);

  s.differentiate = "savgol:31:3";
  s.features = "ddq,q";
  s.lowpass = 20.0;
  const gpcomp::dynamics::ResidualLogOptions parsed = gpcomp::options::to_residual_log_options(s);
  EXPECT_EQ(parsed.differentiation.to_string(), "savgol:31:3");
  using gpcomp::dynamics::Feature;
  EXPECT_EQ(parsed.features, (std::vector<Feature>{Feature::ddq, Feature::q}));
  EXPECT_EQ(parsed.lowpass_hz, 20.0);

  const gpcomp::dynamics::UrdfChainOptions chain = gpcomp::options::to_urdf_chain_options({"base", "tool", {0.0, -9.81, 0.0}});
  EXPECT_EQ(chain.base, "base");
  EXPECT_EQ(chain.tip, "tool");
  EXPECT_EQ(chain.gravity, Eigen::Vector3d(0.0, -9.81, 0.0));
  EXPECT_EQ(gpcomp::options::to_urdf_chain_options({}).gravity, gpcomp::dynamics::UrdfChainOptions{}.gravity);
}

TEST(ResidualSettings, RefusalsNameTheSettingBeforeAnyFileIsRead) {
  const auto refusal = [](const gpcomp::options::ResidualSettings& s) {
    return as_flags(error_message([&] { gpcomp::options::to_residual_log_options(s); }, ErrorCode::usage));
  };
  gpcomp::options::ResidualSettings s;
  EXPECT_TRUE(contains(refusal(s), "give the time column (--time) or the sample period (--dt)"));
  s.time = "t";
  s.dt = 0.01;
  EXPECT_TRUE(contains(refusal(s), "give the time column (--time) or the sample period (--dt)"));
  s.dt = 0.0;
  s.max_gap = 1.0;
  EXPECT_TRUE(contains(refusal(s), "--max-gap must be above 1"));
  s.max_gap = 2.0;
  s.lowpass = -5.0;
  EXPECT_TRUE(contains(refusal(s), "--lowpass must be positive"));
  s.lowpass = 0.0;
  s.trim = -1;
  EXPECT_TRUE(contains(refusal(s), "--trim must not be negative"));
  s.trim = 0;
  s.features = "q,q";
  EXPECT_TRUE(contains(refusal(s), "feature 'q' is listed twice"));
  s.features = "q";
  s.differentiate = "spline";
  EXPECT_FALSE(refusal(s).empty());
  EXPECT_TRUE(contains(as_flags(error_message([] { gpcomp::options::to_urdf_chain_options({"", "", {0.0, 1.0}}); },
                                              ErrorCode::usage)),
                       "--gravity needs 3 values, got 2"));
  EXPECT_TRUE(contains(as_flags(error_message([] { gpcomp::options::to_urdf_chain_options({"", "", {0.0, 1.0, NAN}}); },
                                              ErrorCode::usage)),
                       "--gravity must be finite"));
}

TEST(TrackingSettings, PlanFillsTheScenarioAndTheOnlineOptions) {
  gpcomp::options::TrackingSettings s;
  const gpcomp::options::TrackingPlan pendulum = gpcomp::options::plan_tracking(s);
  const gpcomp::sim::TrackingOptions scenario = gpcomp::sim::pendulum_tracking();
  EXPECT_EQ(pendulum.joints, 1);
  EXPECT_EQ(pendulum.amplitude, 0.3);
  EXPECT_EQ(pendulum.options.duration, scenario.duration);
  EXPECT_EQ(pendulum.options.dt, scenario.dt);
  EXPECT_EQ(pendulum.online, gpcomp::options::OnlineMode::off);
  EXPECT_FALSE(pendulum.changes);
  EXPECT_FALSE(pendulum.schedule);

  s.plant = "planar2";
  s.model = "model.json";  // not read by plan_tracking
  s.policy = "schedule";
  s.duration = 2.5;
  s.payload_change = "1.5:0.25";
  s.online = "window:300";
  s.online_forgetting = 0.99;
  s.online_trigger = "variance:0.25";
  const gpcomp::options::TrackingPlan p = gpcomp::options::plan_tracking(s);
  EXPECT_EQ(p.joints, 2);
  EXPECT_EQ(p.options.duration, 2.5);
  EXPECT_EQ(p.options.dt, gpcomp::sim::planar2_tracking().dt);
  EXPECT_TRUE(p.changes);
  EXPECT_EQ(p.options.payload_change.time, 1.5);
  EXPECT_EQ(p.options.payload_change.mass, 0.25);
  EXPECT_EQ(p.online, gpcomp::options::OnlineMode::window);
  EXPECT_EQ(p.online_options.capacity, 300);
  EXPECT_EQ(p.online_options.forgetting, 0.99);
  EXPECT_EQ(p.online_options.trigger.kind, gpcomp::runtime::AddTrigger::Kind::variance);
  EXPECT_EQ(p.online_options.trigger.variance_ratio, 0.25);
  EXPECT_TRUE(p.schedule);
  EXPECT_TRUE(p.gains.enabled);
  EXPECT_EQ(p.gains.kp_ceiling, 4.0 * p.options.gains.kp);
  EXPECT_FALSE(p.options.schedule.enabled);  // the schedule runs beside the fixed gains, not instead of them
}

TEST(TrackingSettings, LocalExpertsAndTheAmplitudeSchedule) {
  gpcomp::options::TrackingSettings s;
  s.plant = "planar2";
  s.model = "model.json";
  s.online = "window:500,local:100";
  s.online_trigger = "error:2";
  s.amplitude_schedule = "0:1,20:1.5,40:1";
  gpcomp::options::TrackingPlan p = gpcomp::options::plan_tracking(s);
  EXPECT_EQ(p.online, gpcomp::options::OnlineMode::window);
  EXPECT_EQ(p.online_options.capacity, 500);
  EXPECT_TRUE(p.local_experts);
  EXPECT_EQ(p.local_options.expert_size, 100);
  EXPECT_EQ(p.local_options.max_points, 2000);  // 20 NBAR
  EXPECT_EQ(p.local_options.trigger.kind, gpcomp::runtime::AddTrigger::Kind::error);
  EXPECT_EQ(p.segment_starts, (std::vector<double>{0.0, 20.0, 40.0}));
  EXPECT_EQ(p.options.reference.schedule.scales, (std::vector<double>{1.0, 1.5, 1.0}));
  s.online = "local:50:700";
  s.amplitude_schedule.clear();
  p = gpcomp::options::plan_tracking(s);
  EXPECT_EQ(p.online, gpcomp::options::OnlineMode::off);
  EXPECT_EQ(p.local_options.expert_size, 50);
  EXPECT_EQ(p.local_options.max_points, 700);
  EXPECT_TRUE(p.segment_starts.empty());
  const auto refusal = [](const std::string& text) {
    return as_flags(error_message([&] { gpcomp::options::parse_amplitude_schedule(text); }, ErrorCode::usage));
  };
  EXPECT_TRUE(contains(refusal("1:1"), "--amplitude-schedule 1:1: the first start time must be 0"));
  EXPECT_TRUE(contains(refusal("0:1,5:2,5:3"), "at least the blend's 1 s after the one before"));
  EXPECT_TRUE(contains(refusal("0:1,5:2,5.5:3"), "at least the blend's 1 s after the one before"));
  EXPECT_TRUE(contains(refusal("0:1,5:0"), "the scales must be > 0"));
  EXPECT_TRUE(contains(refusal("0:1,x"), "'x' is not T:S"));
  EXPECT_TRUE(contains(refusal("0:1,"), "'' is not T:S"));
}

TEST(TrackingSettings, RefusalsNameTheSettingBeforeAnythingRuns) {
  const auto refusal = [](const gpcomp::options::TrackingSettings& s) {
    return as_flags(error_message([&] { gpcomp::options::plan_tracking(s); }, ErrorCode::usage));
  };
  gpcomp::options::TrackingSettings s;
  s.policy = "schedule";
  EXPECT_TRUE(contains(refusal(s), "--policy schedule needs --model"));
  s.model = "model.json";
  s.gain_ceiling = 10.0;  // below the pendulum's kp = 80: refused before any simulation
  EXPECT_TRUE(contains(refusal(s), "--gain-ceiling 10.000000 is below the scenario's kp 80"));
  s = {};
  s.online = "window:0";
  EXPECT_TRUE(contains(refusal(s), "--online window:0: expected window:C (C >= 1), sparse, local:NBAR[:MAXPOINTS]"));
  for (const char* bad : {"local:0", "local:100:", "local:100:0", "local:1.5", "window:5,sparse", "local:10,local:20",
                          "window:5,", "sparse,window:5"}) {
    s.online = bad;
    EXPECT_TRUE(contains(refusal(s), std::string("--online ") + bad + ": expected window:C")) << bad;
  }
  s.online = "window:2.5";
  EXPECT_TRUE(contains(refusal(s), "expected window:C"));
  s.online = "window:10";
  EXPECT_TRUE(contains(refusal(s), "--online needs --model"));
  s = {};
  s.retrain_every = 1.0;
  EXPECT_TRUE(contains(refusal(s), "--retrain-every needs --online"));
  s = {};
  s.online_forgetting = 0.0;
  EXPECT_TRUE(contains(refusal(s), "--online-forgetting must be in (0, 1]"));
  s = {};
  s.policy = "adaptive";
  EXPECT_TRUE(contains(refusal(s), "--policy 'adaptive': expected full, confidence, schedule"));
  s = {};
  s.payload_change = "5";
  EXPECT_TRUE(contains(refusal(s), "--payload-change 5: expected T:KG"));
  s.payload_change = "5:-1";
  EXPECT_TRUE(contains(refusal(s), "KG must be a number >= 0"));
  s.payload_change = "x:1";
  EXPECT_TRUE(contains(refusal(s), "T must be a number >= 0"));
  s = {};
  s.online_trigger = "error:x";
  EXPECT_TRUE(contains(refusal(s), "--online-trigger error:x: expected always, error:KAPPA or variance:RATIO"));
  s.online_trigger = "error";
  EXPECT_TRUE(contains(refusal(s), "--online-trigger error: expected"));
  EXPECT_EQ(gpcomp::options::parse_add_trigger("error:3").kappa, 3.0);
  EXPECT_EQ(gpcomp::options::parse_add_trigger("always").kind, gpcomp::runtime::AddTrigger{}.kind);
}

}  // namespace
