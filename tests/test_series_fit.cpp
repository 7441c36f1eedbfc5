// Fitting a log sampled in time: thinning (train/thinning.hpp), the selection by held-out time
// blocks (train/model_selection.hpp), the pipeline (train/series_fit.hpp) and its settings
// (options/series_settings.hpp).
#include "gpcomp/train/series_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <string>

#include "gpcomp/options/series_settings.hpp"
#include "gpcomp/options/setting_names.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/train/cross_validation.hpp"
#include "test_support.hpp"

namespace gpcomp::train {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using runtime::BasisFamily;

// Two runs of `per_run` rows 10 ms apart, one input x (white), and two outputs on the line
// 1 + 2 x: y1 plus AR(1) noise of coefficient phi1, y2 plus AR(1) noise of phi2 and `signal`
// times sin(3 x).
Dataset correlated_log(Index per_run, double phi1, double phi2, double signal, unsigned seed) {
  const Index n = 2 * per_run;
  const MatrixXd x = test_support::random_normal(n, 1, seed);
  const MatrixXd w = test_support::random_normal(n, 2, seed + 1);
  VectorXd time(n), runs(n);
  MatrixXd noise(n, 2), y(n, 2);
  const double phi[2] = {phi1, phi2};
  for (Index i = 0; i < n; ++i) {
    runs[i] = i < per_run ? 1.0 : 2.0;
    time[i] = 0.01 * static_cast<double>(i % per_run);
    for (Index o = 0; o < 2; ++o) {
      const double innovation = std::sqrt(1.0 - phi[o] * phi[o]) * w(i, o);
      noise(i, o) = i % per_run == 0 ? w(i, o) : phi[o] * noise(i - 1, o) + innovation;
    }
    y(i, 0) = 1.0 + 2.0 * x(i, 0) + 0.2 * noise(i, 0);
    y(i, 1) = 1.0 + 2.0 * x(i, 0) + signal * std::sin(3.0 * x(i, 0)) + 0.05 * noise(i, 1);
  }
  Dataset data = make_dataset(x, y, {"x"}, {"y1", "y2"});
  data.time = time;
  data.run_labels = runs;
  return data;
}

FitOptions linear_basis_options() {
  FitOptions options;
  options.basis = BasisFamily::linear;
  options.restarts = 0;
  return options;
}


// Automatic thinning keeps rows the shortest crossing time apart over the outputs: the less
// correlated output's (phi 0.5: rho(k) = 0.5^k crosses 0.1 near k = 3.3, against 10.3 for phi
// 0.8), over the runs; the kept rows are thin_rows' at that spacing.
TEST(Thinning, AutomaticSpacingIsTheShortestCrossingTimeOverTheOutputs) {
  const Dataset data = correlated_log(300, 0.5, 0.8, 0.0, 11);
  const FitOptions options = linear_basis_options();
  const auto measured = residual_autocorrelation(data, options);
  ASSERT_EQ(measured.size(), 2u);
  ASSERT_TRUE(measured[0] && measured[1]);
  EXPECT_LT(measured[0]->steps, measured[1]->steps);
  const Thinning thinning = choose_thinning(data, options, {}, measured);
  EXPECT_DOUBLE_EQ(thinning.spacing, crossing_time(*measured[0]));
  EXPECT_GT(thinning.spacing, 0.01 * static_cast<double>(measured[0]->steps - 1));
  EXPECT_LE(thinning.spacing, measured[0]->seconds);
  EXPECT_TRUE(test_support::contains(thinning.reason, "y1"));
  EXPECT_EQ(thinning.kept, thin_rows(data.time, time_runs(data.time, data.run_labels), thinning.spacing));
  EXPECT_LT(thinning.kept.size(), 600u / static_cast<std::size_t>(measured[0]->steps - 1) + 3);
  EXPECT_EQ(thinning.rows, 600);

  // A spacing as given; none; and without a basis the residual is the signal: every row kept.
  const Thinning given = choose_thinning(data, options, {ThinningOptions::Mode::spacing, 0.05}, measured);
  EXPECT_EQ(given.kept, thin_rows(data.time, time_runs(data.time, data.run_labels), 0.05));
  EXPECT_EQ(choose_thinning(data, options, {ThinningOptions::Mode::none, 0.0}, measured).kept.size(), 600u);
  FitOptions plain = options;
  plain.basis = BasisFamily::none;
  const Thinning unbased = choose_thinning(data, plain, {}, residual_autocorrelation(data, plain));
  EXPECT_EQ(unbased.kept.size(), 600u);
  EXPECT_EQ(unbased.spacing, 0.0);
  EXPECT_TRUE(test_support::contains(unbased.reason, "without a basis"));
  EXPECT_EQ(choose_thinning(without_time(data), options, {}, residual_autocorrelation(without_time(data), options)).kept.size(),
            600u);

  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { choose_thinning(data, options, {ThinningOptions::Mode::spacing, 0.0}, measured); },
                                  ErrorCode::usage),
      "ThinningOptions::spacing must be positive"));
  EXPECT_TRUE(test_support::contains(
      test_support::error_message(
          [&] { choose_thinning(without_time(data), options, {ThinningOptions::Mode::spacing, 0.05}, measured); },
          ErrorCode::usage),
      "needs the rows' times"));
}

// fit_series without a selection is fit_gp on the rows thinning keeps; the provenance records the
// rows before and after, the reports the autocorrelation time over every row.
TEST(SeriesFit, AThinnedFitIsTheFitOfTheRowsKept) {
  const Dataset data = correlated_log(300, 0.8, 0.8, 0.0, 21);
  const FitOptions options = linear_basis_options();
  SeriesFitOptions series;
  series.select_blocks = 0;
  const SeriesFitResult fit = fit_series(data, options, series);
  ASSERT_LT(fit.thinning.kept.size(), 200u);
  const FitResult expected = fit_gp(without_time(subset_rows(data, fit.thinning.kept)), options);
  for (std::size_t o = 0; o < 2; ++o) {
    EXPECT_EQ(fit.fit.model.outputs[o].alpha, expected.model.outputs[o].alpha);
    const auto measured = residual_autocorrelation(data, options)[o];
    ASSERT_TRUE(fit.fit.outputs[o].residual_autocorrelation.has_value());
    EXPECT_EQ(fit.fit.outputs[o].residual_autocorrelation->steps, measured->steps);
  }
  EXPECT_EQ(fit.fit.model.training_rows(), static_cast<Index>(fit.thinning.kept.size()));
  EXPECT_EQ(fit.fit.model.provenance.dataset.rows, 600);
  EXPECT_EQ(fit.fit.model.provenance.thinning.rows, static_cast<Index>(fit.thinning.kept.size()));
  EXPECT_DOUBLE_EQ(fit.fit.model.provenance.thinning.spacing, fit.thinning.spacing);
  EXPECT_EQ(fit.fit.model.provenance.selection.blocks, 0);
  EXPECT_TRUE(test_support::contains(fit.selection_note, "as asked"));
}

// Per output: y1 is the line plus correlated noise, where the kernel has nothing to add, and y2 the
// line plus sin(3 x), which only the kernel explains. The scores are those of cross_validate on the
// guarded blocks, computed here; each output of the model is its winner's all-data fit; and the
// model file keeps every score and the choice.
TEST(Selection, EachOutputGetsTheCandidateWithTheLowestHeldOutNlpd) {
  const Dataset data = correlated_log(150, 0.3, 0.3, 1.0, 31);
  const FitOptions options = linear_basis_options();
  SelectionOptions selection;
  selection.blocks = 4;
  selection.guard = 0.03;
  const SelectedFit selected = select_by_blocks(data, options, selection);
  ASSERT_EQ(selected.selection.outputs.size(), 2u);
  const OutputSelection& s1 = selected.selection.outputs[0];
  const OutputSelection& s2 = selected.selection.outputs[1];
  ASSERT_EQ(s1.candidates.size(), 2u);
  EXPECT_EQ(s1.candidates[0].name, "basis alone");
  EXPECT_EQ(s1.candidates[1].name, "basis + kernel");
  EXPECT_EQ(s1.chosen, 0u);
  EXPECT_EQ(s2.chosen, 1u);
  EXPECT_LT(s2.candidates[1].nlpd, s2.candidates[0].nlpd - 0.5);

  const std::vector<Fold> folds =
      guard_folds(make_folds(data.rows(), 4, FoldScheme::blocked), data.time, time_runs(data.time, data.run_labels), 0.03);
  CrossValidationOptions cv_options;
  const CrossValidationResult cv = cross_validate(without_time(data), {"none", "se_ard"}, options, folds, cv_options);
  for (std::size_t o = 0; o < 2; ++o) {
    for (std::size_t c = 0; c < 2; ++c) {
      EXPECT_DOUBLE_EQ(selected.selection.outputs[o].candidates[c].nlpd, cv.kernels[c].outputs[o].nlpd.mean);
    }
  }

  FitOptions alone = options;
  alone.kernel = "none";
  const FitResult basis_alone = fit_gp(without_time(data), alone);
  const FitResult with_kernel = fit_gp(without_time(data), options);
  EXPECT_TRUE(selected.fit.model.outputs[0].kernel.is_zero());
  EXPECT_EQ(selected.fit.model.outputs[0].alpha, basis_alone.model.outputs[0].alpha);
  EXPECT_EQ(selected.fit.model.outputs[1].kernel.spec(), "se_ard");
  EXPECT_EQ(selected.fit.model.outputs[1].alpha, with_kernel.model.outputs[1].alpha);
  EXPECT_EQ(selected.fit.outputs[1].log_parameters, with_kernel.outputs[1].log_parameters);
}

TEST(Selection, TheModelFileKeepsTheScoresTheChoiceAndTheThinning) {
  const Dataset data = correlated_log(150, 0.6, 0.3, 1.0, 41);
  SeriesFitOptions series;
  series.select_blocks = 3;
  const SeriesFitResult fit = fit_series(data, linear_basis_options(), series);
  ASSERT_EQ(fit.selection.blocks, 3);
  const runtime::Model& model = fit.fit.model;
  EXPECT_GT(model.provenance.selection.guard, 0.0);
  for (const runtime::ModelEncoding encoding : {runtime::ModelEncoding::json, runtime::ModelEncoding::cbor}) {
    const std::string bytes = runtime::model_to_bytes(model, encoding);
    const runtime::Model back = runtime::model_from_bytes(
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), encoding);
    EXPECT_EQ(back.provenance.selection.blocks, 3);
    EXPECT_DOUBLE_EQ(back.provenance.selection.guard, model.provenance.selection.guard);
    EXPECT_DOUBLE_EQ(back.provenance.thinning.spacing, fit.thinning.spacing);
    EXPECT_EQ(back.provenance.thinning.rows, static_cast<Index>(fit.thinning.kept.size()));
    for (std::size_t o = 0; o < 2; ++o) {
      const OutputSelection& s = fit.selection.outputs[o];
      ASSERT_EQ(back.provenance.outputs[o].candidates.size(), 2u);
      EXPECT_EQ(back.provenance.outputs[o].chosen, s.candidates[s.chosen].name);
      for (std::size_t c = 0; c < 2; ++c) {
        EXPECT_EQ(back.provenance.outputs[o].candidates[c].name, s.candidates[c].name);
        EXPECT_EQ(back.provenance.outputs[o].candidates[c].kernel, s.candidates[c].kernel);
        EXPECT_DOUBLE_EQ(back.provenance.outputs[o].candidates[c].nlpd, s.candidates[c].nlpd);
      }
    }
  }
}

TEST(Selection, OneCandidateOrNoTimeMeansNoSelectionAndTheNoteSaysWhy) {
  const Dataset data = correlated_log(100, 0.3, 0.3, 1.0, 51);
  FitOptions plain;
  plain.restarts = 0;
  const SeriesFitResult unbased = fit_series(data, plain, {});
  EXPECT_EQ(unbased.selection.blocks, 0);
  EXPECT_TRUE(test_support::contains(unbased.selection_note, "one candidate, the kernel alone"));
  const SeriesFitResult untimed = fit_series(without_time(data), linear_basis_options(), {});
  EXPECT_TRUE(test_support::contains(untimed.selection_note, "no time column"));
  EXPECT_EQ(untimed.fit.model.training_rows(), 200);
  FitOptions sparse = linear_basis_options();
  sparse.method = runtime::ModelMethod::vfe;
  sparse.inducing = 10;
  EXPECT_TRUE(test_support::contains(fit_series(data, sparse, {}).selection_note, "sparse"));
}

TEST(Selection, RefusalsNameTheField) {
  const Dataset data = correlated_log(50, 0.3, 0.3, 1.0, 61);
  const FitOptions options = linear_basis_options();
  const auto refusal = [&](SelectionOptions s) {
    return test_support::error_message([&] { select_by_blocks(data, options, s); }, ErrorCode::usage);
  };
  EXPECT_TRUE(test_support::contains(refusal({1, 0.0, 1}), "SelectionOptions::blocks must be at least 2"));
  EXPECT_TRUE(test_support::contains(refusal({3, -1.0, 1}), "SelectionOptions::guard must be at least 0"));
  EXPECT_TRUE(test_support::contains(refusal({101, 0.0, 1}), "is more than the 100 rows"));
  FitOptions sparse = options;
  sparse.method = runtime::ModelMethod::fitc;
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { select_by_blocks(data, sparse, {}); }, ErrorCode::usage), "method exact or sod"));
  // A guard longer than a run leaves the middle block, which spans both runs, nothing to train on.
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { select_by_blocks(data, options, {3, 10.0, 1}); }, ErrorCode::too_few_rows),
      "leaves no training rows"));
  SeriesFitOptions series;
  series.select_blocks = 1;
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { fit_series(data, options, series); }, ErrorCode::usage), "select_blocks"));
}

// The guard gap is the longest time that reached the threshold; none without a basis.
TEST(Thinning, TheGuardGapIsTheLongestReachedTimeWithABasis) {
  AutocorrelationTime short_one{2, 0.02, true, {1.0, 0.5, 0.05}}, long_one{8, 0.08, true, {}},
      unreached{9, 0.5, false, {}};
  const std::vector<std::optional<AutocorrelationTime>> measured = {short_one, long_one, unreached, std::nullopt};
  FitOptions options = linear_basis_options();
  EXPECT_DOUBLE_EQ(guard_gap(measured, options), 0.08);
  options.basis = BasisFamily::none;
  EXPECT_EQ(guard_gap(measured, options), 0.0);
}

TEST(SeriesSettings, ParseTheTextAndNameTheSettingInErrors) {
  options::SeriesSettings s;
  EXPECT_EQ(options::time_columns(s, {"t", "x"}).time, "t");
  EXPECT_EQ(options::time_columns(s, {"time", "x"}).time, "");
  s.time = "time";
  EXPECT_EQ(options::time_columns(s, {"time", "x"}).time, "time");
  s.time = "none";
  EXPECT_EQ(options::time_columns(s, {"t", "x"}).time, "");
  SeriesFitOptions defaults = options::to_series_fit_options(s);
  EXPECT_EQ(defaults.thinning.mode, ThinningOptions::Mode::automatic);
  EXPECT_EQ(defaults.select_blocks, 5);
  s.thin = "0.04";
  s.select = "blocked:8";
  const SeriesFitOptions given = options::to_series_fit_options(s);
  EXPECT_EQ(given.thinning.mode, ThinningOptions::Mode::spacing);
  EXPECT_DOUBLE_EQ(given.thinning.spacing, 0.04);
  EXPECT_EQ(given.select_blocks, 8);
  s.thin = "none";
  s.select = "none";
  EXPECT_EQ(options::to_series_fit_options(s).thinning.mode, ThinningOptions::Mode::none);
  EXPECT_EQ(options::to_series_fit_options(s).select_blocks, 0);
  const auto flag = [](const std::string& setting) {
    std::string out = "--" + setting;
    for (char& c : out) c = c == '_' ? '-' : c;
    return out;
  };
  for (const std::string bad : {"0", "-1", "4O", "fast", ""}) {
    options::SeriesSettings t;
    t.thin = bad;
    const std::string message = test_support::error_message([&] { options::to_series_fit_options(t); }, ErrorCode::usage);
    EXPECT_TRUE(test_support::contains(options::with_setting_names(message, flag), "--thin must be auto, none or a spacing"));
  }
  for (const std::string bad : {"blocked", "blocked:1", "blocked:x", "random:5", "blocked:5x"}) {
    options::SeriesSettings t;
    t.select = bad;
    const std::string message = test_support::error_message([&] { options::to_series_fit_options(t); }, ErrorCode::usage);
    EXPECT_TRUE(test_support::contains(options::with_setting_names(message, flag), "--select must be blocked:K"));
  }
  EXPECT_EQ(options::with_setting_names("ThinningOptions::spacing must be positive", flag), "--thin must be positive");
  EXPECT_EQ(options::with_setting_names("SelectionOptions::blocks must be", flag), "--select must be");
}

// With FitOptions::noise ou the selection scores a third candidate, the basis + the kernel with
// noise correlated in time; each output's model is its choice's, with or without that noise.
// On rows 10 ms apart y1's noise (phi 0.9) is correlated over a tenth of a second and the
// correlated-noise candidate scores best there.
TEST(Selection, CorrelatedNoiseIsACandidateKeptWhereItsBlocksScoreBest) {
  const Dataset data = correlated_log(150, 0.9, 0.0, 1.0, 41);
  FitOptions options = linear_basis_options();
  options.noise = FitOptions::Noise::ornstein_uhlenbeck;
  const std::vector<Candidate> candidates = selection_candidates(options);
  ASSERT_EQ(candidates.size(), 3u);
  EXPECT_EQ(candidates[2].name, "basis + kernel + correlated noise");
  EXPECT_EQ(candidates[2].noise, FitOptions::Noise::ornstein_uhlenbeck);
  EXPECT_EQ(candidates[1].noise, FitOptions::Noise::white);
  SelectionOptions selection;
  selection.blocks = 4;
  selection.guard = 0.05;
  const SelectedFit selected = select_by_blocks(data, options, selection);
  for (std::size_t o = 0; o < 2; ++o) {
    const OutputSelection& s = selected.selection.outputs[o];
    ASSERT_EQ(s.candidates.size(), 3u);
    const bool correlated = s.chosen == 2;
    const runtime::OutputProvenance& prov = selected.fit.model.provenance.outputs[o];
    EXPECT_EQ(prov.correlated_noise_time_scale > 0.0, correlated) << o;
    EXPECT_EQ(selected.fit.outputs[o].parameter_names.size(), correlated ? 5u : 3u) << o;
  }
  EXPECT_EQ(selected.selection.outputs[0].chosen, 2u);
}

}  // namespace
}  // namespace gpcomp::train
