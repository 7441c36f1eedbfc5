#include "gpcomp/train/correlated_noise.hpp"

#include <cmath>
#include <limits>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {

CorrelatedNoise correlated_noise_of(const Eigen::Ref<const Eigen::VectorXd>& time,
                                    const Eigen::Ref<const Eigen::VectorXd>& run_labels, bool in_time, bool run_offset) {
  if (!in_time && !run_offset) throw Error(ErrorCode::usage, "correlated noise: neither term (in time, run offset) asked for");
  CorrelatedNoise noise;
  noise.time = time;
  noise.in_time = in_time;
  noise.run_offset = run_offset;
  if (in_time) noise.runs = time_runs(time, run_labels);
  if (run_offset) noise.recordings = time_runs(time, run_labels, std::numeric_limits<double>::infinity());
  return noise;
}

namespace {

void check_count(const CorrelatedNoise& noise, const Eigen::Ref<const Eigen::VectorXd>& log_parameters) {
  if (log_parameters.size() != noise.parameter_count()) {
    throw Error(ErrorCode::bad_parameter, "correlated noise: " + std::to_string(noise.parameter_count()) +
                                              " log-parameters expected, got " + std::to_string(log_parameters.size()));
  }
}

void check_size(const CorrelatedNoise& noise, const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                const Eigen::MatrixXd& matrix, const char* what) {
  if (matrix.rows() != noise.time.size() || matrix.cols() != noise.time.size()) {
    throw Error(ErrorCode::bad_parameter, "correlated noise: " + std::to_string(noise.time.size()) + " rows, " + what + " " +
                                              std::to_string(matrix.rows()) + " x " + std::to_string(matrix.cols()));
  }
  check_count(noise, log_parameters);
}

// f(i, j, c_ij, |t_i - t_j| / l_c) for every pair i >= j inside one run of C_t.
template <typename Visit>
void for_each_time_pair(const CorrelatedNoise& noise, double log_variance, double log_time_scale, Visit&& visit) {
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

// f(i, j) for every pair i >= j inside one recording of C_b.
template <typename Visit>
void for_each_recording_pair(const CorrelatedNoise& noise, Visit&& visit) {
  for (const TimeRun& run : noise.recordings.runs) {
    for (Eigen::Index j = run.begin; j < run.end; ++j) {
      for (Eigen::Index i = j; i < run.end; ++i) visit(i, j);
    }
  }
}

}  // namespace

void add_correlated_noise(const CorrelatedNoise& noise, const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                          Eigen::MatrixXd& lower) {
  check_size(noise, log_parameters, lower, "matrix");
  if (noise.in_time) {
    for_each_time_pair(noise, log_parameters[0], log_parameters[1],
                       [&](Eigen::Index i, Eigen::Index j, double c, double) { lower(i, j) += c; });
  }
  if (noise.run_offset) {
    const double offset = std::exp(log_parameters[log_parameters.size() - 1]);
    for_each_recording_pair(noise, [&](Eigen::Index i, Eigen::Index j) { lower(i, j) += offset; });
  }
}

Eigen::VectorXd correlated_noise_contraction(const CorrelatedNoise& noise,
                                             const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                                             const Eigen::MatrixXd& weights_lower) {
  check_size(noise, log_parameters, weights_lower, "weights");
  Eigen::VectorXd sums = Eigen::VectorXd::Zero(noise.parameter_count());
  if (noise.in_time) {
    for_each_time_pair(noise, log_parameters[0], log_parameters[1],
                       [&](Eigen::Index i, Eigen::Index j, double c, double scaled_gap) {
                         const double w = (i == j ? 1.0 : 2.0) * weights_lower(i, j) * c;
                         sums[0] += w;
                         sums[1] += w * scaled_gap;
                       });
  }
  if (noise.run_offset) {
    double total = 0.0;
    for_each_recording_pair(noise, [&](Eigen::Index i, Eigen::Index j) { total += (i == j ? 1.0 : 2.0) * weights_lower(i, j); });
    sums[sums.size() - 1] = std::exp(log_parameters[log_parameters.size() - 1]) * total;
  }
  return sums;
}

CorrelatedNoiseValues correlated_noise_values(const CorrelatedNoise& noise, const Eigen::Ref<const Eigen::VectorXd>& log_parameters) {
  check_count(noise, log_parameters);
  CorrelatedNoiseValues values;
  if (noise.in_time) {
    values.variance = std::exp(log_parameters[0]);
    values.time_scale = std::exp(log_parameters[1]);
  }
  if (noise.run_offset) values.run_offset_variance = std::exp(log_parameters[log_parameters.size() - 1]);
  return values;
}

}  // namespace gpcomp::train
