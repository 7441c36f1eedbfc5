// Noise correlated in time: an Ornstein-Uhlenbeck (Matern 1/2) covariance over the rows' times.
//
// At 0.5-1 kHz neighbouring rows of a robot log share most of their residual noise. With the
// training rows' times t_i and runs (time_series.hpp), the exact GP can model that noise:
//   Ky = K(Z, Z) + C + s_n^2 I,   C_ij = s_c^2 exp(-|t_i - t_j| / l_c) inside one run, 0 across runs,
// with two more log-parameters, log s_c^2 (standardised target units) and log l_c (seconds). C
// is noise: it enters the likelihood and the posterior (alpha = Ky^-1 y, L L^T = Ky), and is left
// out of k(z*, Z) at prediction, since a new state comes at no known time. A new observation's
// noise there has variance s_n^2 + s_c^2 (a correlated disturbance of unknown phase), which is
// the noise variance the frozen model keeps. The derivatives, dC/dlog s_c^2 = C and
// dC/dlog l_c = C o |t_i - t_j| / l_c, are contracted with a weight matrix like the kernel's
// (kernel_matrix.hpp); only pairs inside one run cost anything.
//
// Values are immutable after construction; the functions are stateless and thread-safe.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/train/time_series.hpp"

namespace gpcomp::train {

// The parameter names fit reports and takes bounds, priors and initial values for.
inline constexpr const char* kCorrelatedNoiseVarianceName = "correlated_noise_variance";
inline constexpr const char* kCorrelatedNoiseTimeScaleName = "correlated_noise_time_scale";

struct CorrelatedNoise {
  Eigen::VectorXd time;  // one per training row [s], increasing inside each run
  TimeRuns runs;         // contiguous row blocks (time_runs)
};

// From the rows' times and run labels (labels may be empty). Throws gpcomp::Error (usage) on a
// non-finite time.
CorrelatedNoise correlated_noise_of(const Eigen::Ref<const Eigen::VectorXd>& time,
                                    const Eigen::Ref<const Eigen::VectorXd>& run_labels);

// lower += C (lower triangle, diagonal included) at (log s_c^2, log l_c).
void add_correlated_noise(const CorrelatedNoise& noise, double log_variance, double log_time_scale,
                          Eigen::MatrixXd& lower);

struct CorrelatedNoiseContraction {
  double variance = 0.0;    // sum_ij W_ij dC_ij/dlog s_c^2
  double time_scale = 0.0;  // sum_ij W_ij dC_ij/dlog l_c
};

// Both sums for a symmetric W given by its lower triangle.
CorrelatedNoiseContraction correlated_noise_contraction(const CorrelatedNoise& noise, double log_variance, double log_time_scale,
                                             const Eigen::MatrixXd& weights_lower);

}  // namespace gpcomp::train
