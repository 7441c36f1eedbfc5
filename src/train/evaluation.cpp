#include "gpcomp/train/evaluation.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <span>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/standardization.hpp"
#include "gpcomp/train/training_region.hpp"

namespace gpcomp::train {
using runtime::Model;
using runtime::OutputModel;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::VarianceKind;
using runtime::predict_status_message;

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& n : names) text.append(text.empty() ? "" : ", ").append(n);
  return text;
}

std::span<const double> span_of(const Eigen::VectorXd& v) {
  return std::span<const double>(v.data(), static_cast<std::size_t>(v.size()));
}

Eigen::VectorXd rows_of(const Eigen::VectorXd& v, const std::vector<Eigen::Index>& rows) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) out[static_cast<Eigen::Index>(i)] = v[rows[i]];
  return out;
}

// NaN metrics with count 0, for an empty part of the split.
OutputMetrics empty_metrics(const std::string& name) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  OutputMetrics m;
  m.name = name;
  m.target_mean = m.target_variance = m.mse = m.rmse = m.mae = m.max_abs_error = nan;
  m.smse = m.r_squared = m.explained_vs_zero = m.mean_std = m.nlpd = m.msll = nan;
  m.coverage_1sigma = m.coverage_2sigma = nan;
  return m;
}

}  // namespace

ModelEvaluation evaluate(const std::shared_ptr<const Model>& model_ptr, const Dataset& data,
                         const std::vector<TrainingMoments>& training, int threads) {
  const Model& model = *model_ptr;
  std::vector<std::string> output_names;
  for (const OutputModel& o : model.outputs) output_names.push_back(o.name);
  if (data.input_names != model.input_names || data.output_names != output_names) {
    throw Error(ErrorCode::usage, "evaluate: the data have inputs " + joined(data.input_names) + " and outputs " +
                                      joined(data.output_names) + ", the model needs inputs " + joined(model.input_names) +
                                      " and outputs " + joined(output_names));
  }
  const Eigen::Index rows = data.rows(), m = model.output_dim();
  if (!training.empty() && static_cast<Eigen::Index>(training.size()) != m) {
    throw Error(ErrorCode::usage, "evaluate: " + std::to_string(training.size()) + " training moments for " +
                                      std::to_string(m) + " outputs");
  }
  ModelEvaluation ev;
  ev.means.resize(rows, m);
  Predictor predictor(model_ptr, VarianceKind::observation);
  PredictStatus status;
  if (model.has_variance()) {
    Eigen::MatrixXd variances(rows, m);
    status = predictor.predict_batch(data.inputs, ev.means, variances, threads);
    ev.stds = variances.cwiseSqrt();
  } else {
    status = predictor.predict_batch(data.inputs, ev.means, threads);
    ev.notes.push_back(
        "the model has no variances (fitted with --no-variance): NLPD, MSLL, coverage and calibration are omitted");
  }
  if (status != PredictStatus::ok) {
    throw Error(ErrorCode::numerical, std::string("prediction failed: ").append(predict_status_message(status)));
  }
  for (Eigen::Index o = 0; o < m; ++o) {
    const OutputModel& out = model.outputs[static_cast<std::size_t>(o)];
    const Eigen::VectorXd y = data.outputs.col(o), mu = ev.means.col(o);
    Eigen::VectorXd s;
    if (ev.stds.size() > 0) s = ev.stds.col(o);
    std::optional<TrainingMoments> moments;
    if (!training.empty()) {
      moments = training[static_cast<std::size_t>(o)];
    } else if (out.target_scale > 0.0 && std::isfinite(out.target_scale)) {
      moments = TrainingMoments{out.target_mean, out.target_scale * out.target_scale};
    } else if (s.size() > 0) {
      ev.notes.push_back(out.name + ": the model stores no training variance, so MSLL is omitted");
    }
    ev.metrics.push_back(compute_output_metrics(span_of(y), span_of(mu), span_of(s), moments, out.name));
  }
  if (model.training_region.recorded) {
    RegionSplit split;
    split.max_distance = model.training_region.max_distance;
    split.distances = training_region_distances(model, standardize(data.inputs, model.input_standardization));
    std::vector<Eigen::Index> inside, outside;
    for (Eigen::Index i = 0; i < rows; ++i) (split.distances[i] > split.max_distance ? outside : inside).push_back(i);
    split.rows_outside = static_cast<Eigen::Index>(outside.size());
    for (Eigen::Index o = 0; o < m; ++o) {
      const OutputModel& out = model.outputs[static_cast<std::size_t>(o)];
      const std::optional<TrainingMoments> moments =
          training.empty() ? std::optional<TrainingMoments>(TrainingMoments{out.target_mean, out.target_scale * out.target_scale})
                           : std::optional<TrainingMoments>(training[static_cast<std::size_t>(o)]);
      const auto score = [&](const std::vector<Eigen::Index>& part) {
        if (part.empty()) return empty_metrics(out.name);
        const Eigen::VectorXd y = rows_of(data.outputs.col(o), part), mu = rows_of(ev.means.col(o), part);
        Eigen::VectorXd s;
        if (ev.stds.size() > 0) s = rows_of(ev.stds.col(o), part);
        return compute_output_metrics(span_of(y), span_of(mu), span_of(s), moments, out.name);
      };
      split.inside.push_back(score(inside));
      split.outside.push_back(score(outside));
    }
    ev.region = std::move(split);
  }
  return ev;
}

}  // namespace gpcomp::train
