#include "gpcomp/train/evaluation.hpp"

#include <cmath>
#include <optional>
#include <span>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/predictor.hpp"

namespace gpcomp::train {
namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& n : names) text.append(text.empty() ? "" : ", ").append(n);
  return text;
}

std::span<const double> span_of(const Eigen::VectorXd& v) {
  return std::span<const double>(v.data(), static_cast<std::size_t>(v.size()));
}

}  // namespace

ModelEvaluation evaluate(const std::shared_ptr<const Model>& model_ptr, const Dataset& data,
                         const std::vector<TrainingMoments>& training) {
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
    status = predictor.predict_batch(data.inputs, ev.means, variances);
    ev.stds = variances.cwiseSqrt();
  } else {
    status = predictor.predict_batch(data.inputs, ev.means);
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
  return ev;
}

}  // namespace gpcomp::train
