#include "gpcomp/train/fit_report.hpp"

#include <cmath>
#include <sstream>

namespace gpcomp::train {
using runtime::method_name;


using nlohmann::json;

std::vector<std::string> fit_warnings(const FitResult& fit) {
  std::vector<std::string> warnings;
  for (const OutputFitReport& r : fit.outputs) {
    for (const std::string& hit : r.suspicious_bound_hits) {
      std::string w = r.output + ": " + hit + " bound reached";
      if (hit.find("noise_variance (lower)") != std::string::npos) w.append(" (the fit finds no noise: exact labels, or overfitting)");
      warnings.push_back(w.append("; widen it with FitOptions::bounds if that is not intended"));
    }
    if (r.hit_iteration_limit) {
      warnings.push_back(r.output + ": the optimiser stopped on its iteration limit (FitOptions::optimizer.max_iterations)");
    }
    if (r.jitter > 0.0) {
      std::ostringstream w;
      w << r.output << ": Cholesky needed a diagonal jitter of " << r.jitter;
      warnings.push_back(w.str());
    }
  }
  return warnings;
}

namespace {

// null without times; else the lag in seconds and in rows, and whether rho fell below 0.1 within
// the lags searched (if not, `seconds` is a lower bound).
json autocorrelation_json(const std::optional<AutocorrelationTime>& a) {
  if (!a) return nullptr;
  return {{"seconds", a->seconds}, {"steps", a->steps}, {"reached", a->reached}};
}

json output_fit_report_to_json(const OutputFitReport& r, const std::string& optimizer) {
  json hyper = json::object();
  for (std::size_t i = 0; i < r.parameter_names.size(); ++i) {
    hyper[r.parameter_names[i]] = std::exp(r.log_parameters[static_cast<Eigen::Index>(i)]);
  }
  json starts = json::array();
  for (const StartReport& s : r.starts) {
    starts.push_back({{"start", s.start}, {"ok", s.ok}, {"log_marginal_likelihood", s.log_marginal_likelihood},
                      {"loo_log_probability", s.loo_log_probability}, {"objective", s.objective},
                      {"iterations", s.iterations}, {"evaluations", s.evaluations}, {"stop_reason", s.stop_reason}});
  }
  json basis = json::array();  // beta's posterior per column, in basis_units
  for (std::size_t i = 0; i < r.basis_names.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    basis.push_back({{"column", r.basis_names[i]}, {"mean", r.basis_mean[k]}, {"sd", r.basis_sd[k]}});
  }
  return {{"name", r.output},
          {"hyperparameters", std::move(hyper)},
          {"basis", std::move(basis)},
          {"basis_units", r.basis_units},
          {"coulomb_velocity", std::isfinite(r.coulomb_velocity) ? json(r.coulomb_velocity) : json(nullptr)},
          {"coulomb_velocity_learned", r.coulomb_velocity_learned},
          {"run_offset_sd", std::isfinite(r.run_offset_sd) ? json(r.run_offset_sd) : json(nullptr)},
          {"log_marginal_likelihood", r.log_marginal_likelihood},
          {"loo_log_probability", r.loo_log_probability},
          {"log_prior", r.log_prior},
          {"iterations", r.iterations},
          {"evaluations", r.evaluations},
          {"optimizer", optimizer},
          {"stop_reason", r.stop_reason},
          {"hit_iteration_limit", r.hit_iteration_limit},
          {"bound_hits", r.bound_hits},
          {"suspicious_bound_hits", r.suspicious_bound_hits},
          {"inputs_without_effect", r.inputs_without_effect},
          {"inputs_nearly_linear", r.inputs_nearly_linear},
          {"jitter", r.jitter},
          {"fit_seconds", r.seconds},
          {"best_start", r.best_start},
          {"residual_autocorrelation", autocorrelation_json(r.residual_autocorrelation)},
          {"starts", std::move(starts)}};
}

}  // namespace

json fit_report_to_json(const FitResult& fit, const FitOptions& options) {
  json outputs = json::array();
  for (const OutputFitReport& r : fit.outputs) outputs.push_back(output_fit_report_to_json(r, fit.optimizer));
  return {{"rows", fit.model.provenance.dataset.rows},
          {"inputs", fit.model.input_names},
          {"kernel", fit.model.outputs.empty() ? options.kernel : fit.model.outputs[0].kernel.spec()},
          {"objective", objective_name(options.objective)},
          {"method", method_name(fit.method)},
          {"method_reason", fit.method_reason},
          {"inducing", fit.inducing},
          {"optimizer", fit.optimizer},
          {"restarts", options.restarts},
          {"seed", options.seed},
          {"seconds", fit.seconds},
          {"outputs", std::move(outputs)},
          {"warnings", fit_warnings(fit)}};
}

json series_report_to_json(const SeriesFitResult& fit, const FitOptions& options) {
  json report = fit_report_to_json(fit.fit, options);
  const Thinning& t = fit.thinning;
  report["thinning"] = {{"spacing", t.spacing}, {"rows", t.rows}, {"rows_kept", t.kept.size()}, {"reason", t.reason}};
  json outputs = json::array();
  for (const OutputSelection& o : fit.selection.outputs) {
    json candidates = json::array();
    for (const CandidateScore& c : o.candidates) {
      candidates.push_back({{"name", c.name}, {"kernel", c.kernel}, {"nlpd", c.nlpd}, {"smse", c.smse},
                            {"coverage_2sigma", c.coverage_2sigma}});
    }
    outputs.push_back({{"output", o.output}, {"chosen", o.candidates[o.chosen].name}, {"candidates", std::move(candidates)}});
  }
  report["selection"] = {{"blocks", fit.selection.blocks}, {"guard", fit.selection.guard}, {"note", fit.selection_note},
                         {"outputs", std::move(outputs)}};
  return report;
}

}  // namespace gpcomp::train
