// The options library: the settings' defaults agree with the typed options they fill, the text
// forms parse or are refused naming the setting, and library field names reach each front end in
// its own spelling.
#include <string>

#include <gtest/gtest.h>

#include "gpcomp/options/fit_settings.hpp"
#include "gpcomp/options/parameter_values.hpp"
#include "gpcomp/options/setting_names.hpp"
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
  EXPECT_EQ(typed.restarts, 3);  // gp-fit's: three restarts beyond the data-driven start
  EXPECT_EQ(gpcomp::options::CvSettings{}.fit.restarts, 1);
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
  s.gravity = {0.0, -9.81};
  EXPECT_TRUE(contains(refusal(s, ErrorCode::usage), "FitSettings::gravity needs 3 values, got 2"));
  s = {};
  s.coulomb_velocity = 0.0;
  EXPECT_TRUE(contains(refusal(s, ErrorCode::usage), "FitSettings::coulomb_velocity must be positive"));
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
  EXPECT_EQ(as_flags("CrossValidationOptions::with_loo and FitSettings::basis_share"), "--loo and --basis-share");
  EXPECT_EQ(as_keywords("FitOptions::initial_values, FitOptions::restarts."), "<init>, <restarts>.");
  EXPECT_EQ(as_flags("ResidualLogOptions::lowpass_hz and ResidualLogOptions::q; UrdfChainOptions::tip"),
            "--lowpass and --q; --tip");
  // A field without a setting, or a name that only starts like one, stays as written.
  EXPECT_EQ(as_flags("FitOptions::rigid_body.chain is empty"), "FitOptions::rigid_body.chain is empty");
  EXPECT_EQ(as_flags("FitOptions::basis_names"), "FitOptions::basis_names");
  EXPECT_EQ(as_flags("no field here"), "no field here");
}

}  // namespace
