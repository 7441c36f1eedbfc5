#include "gpcomp/train/correlated_noise.hpp"

#include <cmath>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {

CorrelatedNoise correlated_noise_of(const Eigen::Ref<const Eigen::VectorXd>& time,
                                    const Eigen::Ref<const Eigen::VectorXd>& run_labels) {
  CorrelatedNoise noise;
  noise.time = time;
  noise.runs = time_runs(time, run_labels);
  return noise;
}

namespace {

// f(i, j, c_ij, |t_i - t_j|) for every pair i >= j inside one run.
template <typename Visit>
void for_each_pair(const CorrelatedNoise& noise, double log_variance, double log_time_scale, Visit&& visit) {
  const double variance = std::exp(log_variance), rate = std::exp(-log_time_scale);
  for (const TimeRun& run : noise.runs.runs) {
    for (Eigen::Index j = run.begin; j < run.end; ++j) {
      for (Eigen::Index i = j; i < run.end; ++i) {
        const double gap = std::abs(noise.time[i] - noise.time[j]);
        visit(i, j, variance * std::exp(-gap * rate), gap * rate);
      }
    }
  }
}

}  // namespace

void add_correlated_noise(const CorrelatedNoise& noise, double log_variance, double log_time_scale,
                          Eigen::MatrixXd& lower) {
  if (lower.rows() != noise.time.size() || lower.cols() != noise.time.size()) {
    throw Error(ErrorCode::bad_parameter, "correlated noise: " + std::to_string(noise.time.size()) + " rows, matrix " +
                                              std::to_string(lower.rows()) + " x " + std::to_string(lower.cols()));
  }
  for_each_pair(noise, log_variance, log_time_scale,
                [&](Eigen::Index i, Eigen::Index j, double c, double) { lower(i, j) += c; });
}

CorrelatedNoiseContraction correlated_noise_contraction(const CorrelatedNoise& noise, double log_variance, double log_time_scale,
                                             const Eigen::MatrixXd& weights_lower) {
  if (weights_lower.rows() != noise.time.size() || weights_lower.cols() != noise.time.size()) {
    throw Error(ErrorCode::bad_parameter, "correlated noise: " + std::to_string(noise.time.size()) + " rows, weights " +
                                              std::to_string(weights_lower.rows()) + " x " + std::to_string(weights_lower.cols()));
  }
  double variance_sum = 0.0, scale_sum = 0.0;
  for_each_pair(noise, log_variance, log_time_scale, [&](Eigen::Index i, Eigen::Index j, double c, double scaled_gap) {
    const double w = (i == j ? 1.0 : 2.0) * weights_lower(i, j) * c;
    variance_sum += w;
    scale_sum += w * scaled_gap;
  });
  return {variance_sum, scale_sum};
}

}  // namespace gpcomp::train
