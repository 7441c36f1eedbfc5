// Internal to the gpcomp libraries (a detail/ header: installed for them, not part of the API).
// The pieces of fit_gp's starting points (fit.hpp), which the tests check one by one: the bounds
// of the log-hyperparameters, the data-driven first start, the random restarts, and the sample
// size of the inducing inputs' k-means.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/kernel.hpp"

namespace gpcomp::train::detail {

// Bounds in log space, from the kernel's defaults and overrides.
void resolve_log_bounds(const runtime::Kernel& kernel, const std::map<std::string, runtime::ParameterBounds>& overrides,
                        Eigen::VectorXd& lower, Eigen::VectorXd& upper);
// lower[i], upper[i] <- log of `bounds` (natural units) for the parameter `name`; throws
// gpcomp::Error(bad_parameter) unless 0 < lower < upper < inf.
void set_log_bounds(const std::string& name, const runtime::ParameterBounds& bounds, Eigen::Index i,
                    Eigen::VectorXd& lower, Eigen::VectorXd& upper);
// Length scales from the spread of each standardised input (half its range), signal variance
// from the output variance, noise a hundredth of it; clamped into the bounds.
Eigen::VectorXd data_driven_start(const runtime::Kernel& kernel, const Eigen::MatrixXd& standardized_inputs,
                                  const Eigen::VectorXd& standardized_targets, const Eigen::VectorXd& lower,
                                  const Eigen::VectorXd& upper);
// The same from the inputs' ranges and the targets' variance.
Eigen::VectorXd data_driven_start(const runtime::Kernel& kernel, const Eigen::VectorXd& input_low, const Eigen::VectorXd& input_high,
                                  double target_variance, const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);
// k-means++ initialises the inducing inputs on every row up to this many rows, and beyond on this
// many rows drawn at random (seeded by FitOptions::seed).
inline constexpr Eigen::Index kmeans_sample_rows = 65536;
// `count` points drawn log-uniformly inside the bounds from (seed, output).
std::vector<Eigen::VectorXd> random_starts(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, int count,
                                           std::uint64_t seed, int output);

}  // namespace gpcomp::train::detail
