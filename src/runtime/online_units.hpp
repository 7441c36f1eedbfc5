// Internal to the runtime library. What the learners of the control loop (OnlineGp, LocalGp) share
// at their boundary with the user: the checks of the model and the trigger at construction, of a
// query and of an observation, the standardised input, the trigger's test, and a standardised
// prediction turned into the user's units.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/explicit_basis.hpp"
#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/runtime/variance_kind.hpp"

namespace gpcomp::runtime::detail {

// Throws Error(usage), naming `learner` ("online GP", "local GP"), for an output fitted with
// correlated noise (`why`: what the learner cannot do with it) or a trigger's negative threshold.
inline void check_learner_model(const Model& model, const AddTrigger& trigger, const char* learner, const char* why) {
  for (const OutputProvenance& o : model.provenance.outputs) {
    if (o.correlated_noise()) {
      throw Error(ErrorCode::usage, std::string(learner) + ": output '" + o.name + "' was fitted with correlated noise " +
                                        "(FitOptions::noise ou or a per-run offset), " + why + ": fit it with white noise");
    }
  }
  if (!(trigger.kappa >= 0.0) || !(trigger.variance_ratio >= 0.0)) {
    throw Error(ErrorCode::usage, std::string(learner) + ": the trigger's kappa and variance ratio must be >= 0");
  }
}

// A query's status before prediction: ok, or why it cannot be answered.
inline PredictStatus query_status(const Model& model, const double* x, const double* mean) noexcept {
  if (x == nullptr || mean == nullptr) return PredictStatus::wrong_input_dimension;
  for (Eigen::Index k = 0; k < model.input_dim(); ++k) {
    if (!std::isfinite(x[k])) return PredictStatus::non_finite_input;
  }
  return PredictStatus::ok;
}

// z = (x - mean) / scale, and the basis evaluator's input when the model has a basis.
inline void standardise_input(const Model& model, const double* x, Eigen::VectorXd& z, BasisEvaluator& basis) noexcept {
  const Standardization& s = model.input_standardization;
  z = (Eigen::Map<const Eigen::VectorXd>(x, model.input_dim()) - s.mean).cwiseQuotient(s.scale);
  if (model.basis != BasisFamily::none) basis.set_input(x, z.data());
}

// Targets beyond this in the model's standardised units are refused: sums of their products
// could overflow.
inline constexpr double kLargestTarget = 1e100;

// Whether x (input_dim raw values) and y (output_dim raw values) may enter: both given, finite,
// and every target within kLargestTarget standardised.
inline bool valid_observation(const Model& model, const double* x, const double* y) noexcept {
  if (x == nullptr || y == nullptr) return false;
  for (Eigen::Index k = 0; k < model.input_dim(); ++k) {
    if (!std::isfinite(x[k])) return false;
  }
  for (std::size_t o = 0; o < model.outputs.size(); ++o) {
    const OutputModel& om = model.outputs[o];
    if (!std::isfinite(y[o]) || !(std::abs((y[o] - om.target_mean) / om.target_scale) <= kLargestTarget)) return false;
  }
  return true;
}

// mean = target_mean + target_scale m, variance = target_scale^2 (latent [+ noise: observation]).
inline void to_user_units(const OutputModel& om, VarianceKind kind, double m, double latent, double& mean,
                          double& variance) noexcept {
  mean = om.target_mean + om.target_scale * m;
  const double noise = kind == VarianceKind::observation ? om.noise_variance() : 0.0;
  variance = om.target_scale * om.target_scale * (latent + noise);
}

// Whether one output's prediction before the point enters fires the trigger (online_gp.hpp's
// AddTrigger), all in standardised units: error |y - mean|, the latent and prior variances.
inline bool trigger_fires(const AddTrigger& trigger, double error, double latent, double noise, double prior) noexcept {
  const bool error_fires = error > trigger.kappa * std::sqrt(latent + noise);
  const bool variance_fires = latent > trigger.variance_ratio * prior;
  switch (trigger.kind) {
    case AddTrigger::Kind::error: return error_fires;
    case AddTrigger::Kind::variance: return variance_fires;
    case AddTrigger::Kind::error_or_variance: return error_fires || variance_fires;
    case AddTrigger::Kind::always: return true;
  }
  return true;
}

}  // namespace gpcomp::runtime::detail
