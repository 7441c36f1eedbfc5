// Excitation signals, numerical differentiation and reproducible Gaussian noise for the simulators.
//
//   multi-sine    q(t)   = offset + sum_i a_i sin(w_i t + phi_i)
//                 dq(t)  =          sum_i a_i w_i cos(w_i t + phi_i)
//                 ddq(t) =        - sum_i a_i w_i^2 sin(w_i t + phi_i)
//
//   gradient      numpy's np.gradient(y, h) with the default edge_order = 1:
//                 g_0 = (y_1 - y_0) / h,   g_k = (y_{k+1} - y_{k-1}) / (2 h),   g_{n-1} = (y_{n-1} - y_{n-2}) / h
//
//   noise         z = sqrt(-2 ln u1) cos(2 pi u2),  z' = sqrt(-2 ln u1) sin(2 pi u2)   (Box-Muller)
//                 with u = ((x >> 11) + 0.5) 2^-53 in (0, 1) from the raw outputs x of std::mt19937_64,
//                 whose sequence the C++ standard fixes, so a seed gives the same noise everywhere
//                 (std::normal_distribution is implementation-defined).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Core>

namespace gpcomp::sim {

// One joint's excitation: a sum of sines around an offset. Frequencies in rad/s, phases in rad;
// amplitudes, frequencies and phases have the same size.
struct MultiSine {
  double offset = 0.0;
  Eigen::VectorXd amplitudes;
  Eigen::VectorXd frequencies;
  Eigen::VectorXd phases;

  double position(double t) const;
  double velocity(double t) const;
  double acceleration(double t) const;
};

// A piecewise scale of a trajectory's sines around their offsets: scale s_i from start time T_i
// on (T_0 = 0, each T_i at least `ramp` after the one before), blended from the previous scale over
// `ramp` seconds after T_i by the quintic 6u^5 - 15u^4 + 10u^3, so that position, velocity and
// acceleration stay continuous. Empty: scale 1.
struct AmplitudeSchedule {
  std::vector<double> starts, scales;
  double ramp = 1.0;  // [s]

  // s(t), ds/dt and d2s/dt2.
  void at(double t, double& scale, double& rate, double& curvature) const;
};

// A multi-joint excitation, one MultiSine per joint, its sines scaled by the schedule:
//   q(t) = offset + s(t) r(t),  dq = s r' + s' r,  ddq = s r'' + 2 s' r' + s'' r   (r = q_sines - offset)
// The derivatives are analytic.
struct MultiSineTrajectory {
  std::vector<MultiSine> joints;
  AmplitudeSchedule schedule;

  Eigen::VectorXd position(double t) const;
  Eigen::VectorXd velocity(double t) const;
  Eigen::VectorXd acceleration(double t) const;
};

// Number of samples t_k = k dt, k = 0..n-1, covering [0, duration): llround(duration / dt), so that
// 5 / 0.01 gives 500 despite rounding in the division. Throws gpcomp::Error (usage) unless
// duration and dt are finite and positive and 2 <= n <= max_sample_count.
inline constexpr std::size_t max_sample_count = 50'000'000;
std::size_t sample_count(double duration, double dt);

// np.gradient(values, spacing) (edge_order = 1); needs at least two values.
Eigen::VectorXd gradient(const Eigen::VectorXd& values, double spacing);

// Deterministic standard normal numbers (see the header comment). Values come in Box-Muller
// pairs: the cosine branch first, then the sine branch.
class GaussianNoise {
 public:
  explicit GaussianNoise(std::uint64_t seed) : engine_(seed) {}

  double operator()();

 private:
  std::mt19937_64 engine_;
  std::optional<double> spare_;
};

}  // namespace gpcomp::sim
