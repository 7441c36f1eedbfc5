// Noise correlated within a run: in time (Ornstein-Uhlenbeck, Matern 1/2) and as an offset that
// is constant within a run and changes between runs.
//
// At 0.5-1 kHz neighbouring rows of a robot log share most of their residual noise, and a torque
// sensor's bias may change from one recording to the next. With the training rows' times t_i and
// runs (time_series.hpp), the exact GP can model both:
//   Ky = K(Z, Z) + C + s_n^2 I,   C = C_t + C_b,
//   C_t,ij = s_c^2 exp(-|t_i - t_j| / l_c)   inside one run (cut at gaps, time_runs), 0 across runs
//   C_b,ij = s_b^2                            inside one recording (cut only where the run label
//                                             changes or the time does not increase), 0 across
// C_t has two log-parameters, log s_c^2 (standardised target units) and log l_c (seconds); C_b
// has one, log s_b^2 (standardised target units): a per-run constant b_r ~ N(0, s_b^2) integrated
// out, the same as one indicator basis column per recording with that prior (R&W sec. 2.7). C is
// noise: it enters the likelihood and the posterior (alpha = Ky^-1 y, L L^T = Ky), and is left
// out of k(z*, Z) at prediction, since a new state comes at no known time and from no known run.
// A new observation's noise there has variance s_n^2 + s_c^2 + s_b^2 (correlated_noise_values),
// the noise variance the frozen model keeps. The derivatives, dC_t/dlog s_c^2 = C_t,
// dC_t/dlog l_c = C_t o |t_i - t_j| / l_c and dC_b/dlog s_b^2 = C_b, are contracted with a weight
// matrix like the kernel's (kernel_matrix.hpp); only pairs inside one run cost anything.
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
inline constexpr const char* kRunOffsetVarianceName = "run_offset_variance";

struct CorrelatedNoise {
  Eigen::VectorXd time;  // one per training row [s], increasing inside each run
  bool in_time = true;   // C_t, over `runs`
  TimeRuns runs;         // contiguous row blocks (time_runs)
  bool run_offset = false;  // C_b, over `recordings`
  TimeRuns recordings;      // time_runs without gap cuts

  // Its log-parameters, in this order: (log s_c^2, log l_c) if in_time, then log s_b^2 if
  // run_offset.
  Eigen::Index parameter_count() const { return (in_time ? 2 : 0) + (run_offset ? 1 : 0); }
};

// From the rows' times and run labels (labels may be empty; without labels, a recording ends where
// the time does not increase). Throws gpcomp::Error (usage) on a non-finite time, and when neither
// term is asked for.
CorrelatedNoise correlated_noise_of(const Eigen::Ref<const Eigen::VectorXd>& time,
                                    const Eigen::Ref<const Eigen::VectorXd>& run_labels, bool in_time = true,
                                    bool run_offset = false);

// lower += C (lower triangle, diagonal included) at its log-parameters (parameter_count()).
void add_correlated_noise(const CorrelatedNoise& noise, const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                          Eigen::MatrixXd& lower);

// sum_ij W_ij dC_ij/dtheta_k for each of its log-parameters theta_k, for a symmetric W given by
// its lower triangle.
Eigen::VectorXd correlated_noise_contraction(const CorrelatedNoise& noise,
                                             const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                                             const Eigen::MatrixXd& weights_lower);

// Its parameters in natural units, from its log-parameters (parameter_count()); a term it does
// not have reads 0. The one place that knows their order.
struct CorrelatedNoiseValues {
  double variance = 0.0;             // s_c^2
  double time_scale = 0.0;           // l_c [s]
  double run_offset_variance = 0.0;  // s_b^2
  // What C adds to a new observation's noise (C_ii): s_c^2 + s_b^2.
  double new_observation_variance() const { return variance + run_offset_variance; }
};
CorrelatedNoiseValues correlated_noise_values(const CorrelatedNoise& noise, const Eigen::Ref<const Eigen::VectorXd>& log_parameters);

}  // namespace gpcomp::train
