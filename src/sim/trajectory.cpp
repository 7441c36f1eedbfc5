#include "gpcomp/sim/trajectory.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <string>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/csv.hpp"

namespace gpcomp::sim {
namespace {

std::string shortest(double value) { return table::shortest_number(value); }

}  // namespace

// Plain loops rather than Eigen reductions: the summation order is then fixed, which keeps the
// generated data sets identical between builds.
double MultiSine::position(double t) const {
  assert(amplitudes.size() == frequencies.size() && amplitudes.size() == phases.size());
  double q = offset;
  for (Eigen::Index i = 0; i < amplitudes.size(); ++i) {
    q += amplitudes[i] * std::sin(frequencies[i] * t + phases[i]);
  }
  return q;
}

double MultiSine::velocity(double t) const {
  assert(amplitudes.size() == frequencies.size() && amplitudes.size() == phases.size());
  double dq = 0.0;
  for (Eigen::Index i = 0; i < amplitudes.size(); ++i) {
    dq += amplitudes[i] * frequencies[i] * std::cos(frequencies[i] * t + phases[i]);
  }
  return dq;
}

double MultiSine::acceleration(double t) const {
  assert(amplitudes.size() == frequencies.size() && amplitudes.size() == phases.size());
  double ddq = 0.0;
  for (Eigen::Index i = 0; i < amplitudes.size(); ++i) {
    ddq -= amplitudes[i] * frequencies[i] * frequencies[i] * std::sin(frequencies[i] * t + phases[i]);
  }
  return ddq;
}

void AmplitudeSchedule::at(double t, double& scale, double& rate, double& curvature) const {
  scale = 1.0;
  rate = curvature = 0.0;
  if (scales.empty()) return;
  scale = scales.front();
  for (std::size_t i = 1; i < std::min(starts.size(), scales.size()); ++i) {
    if (t < starts[i]) break;
    const double from = scales[i - 1], to = scales[i];
    const double u = ramp > 0.0 ? std::min(1.0, (t - starts[i]) / ramp) : 1.0;
    const double step = to - from;
    scale = from + step * u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
    if (u < 1.0) {
      rate = step * 30.0 * u * u * (1.0 - u) * (1.0 - u) / ramp;
      curvature = step * 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (ramp * ramp);
    } else {
      rate = curvature = 0.0;
    }
  }
}

namespace {

// q, dq or ddq (derivative 0, 1, 2) of every joint at t.
Eigen::VectorXd scaled(const MultiSineTrajectory& trajectory, double t, int derivative) {
  double s = 1.0, ds = 0.0, dds = 0.0;
  trajectory.schedule.at(t, s, ds, dds);
  Eigen::VectorXd out(static_cast<Eigen::Index>(trajectory.joints.size()));
  for (std::size_t j = 0; j < trajectory.joints.size(); ++j) {
    const MultiSine& joint = trajectory.joints[j];
    if (trajectory.schedule.scales.empty()) {  // exactly the sines' own values
      out[static_cast<Eigen::Index>(j)] = derivative == 0 ? joint.position(t) : derivative == 1 ? joint.velocity(t) : joint.acceleration(t);
      continue;
    }
    const double r = joint.position(t) - joint.offset, dr = joint.velocity(t);
    double value = 0.0;
    if (derivative == 0) value = joint.offset + s * r;
    if (derivative == 1) value = s * dr + ds * r;
    if (derivative == 2) value = s * joint.acceleration(t) + 2.0 * ds * dr + dds * r;
    out[static_cast<Eigen::Index>(j)] = value;
  }
  return out;
}

}  // namespace

Eigen::VectorXd MultiSineTrajectory::position(double t) const { return scaled(*this, t, 0); }
Eigen::VectorXd MultiSineTrajectory::velocity(double t) const { return scaled(*this, t, 1); }
Eigen::VectorXd MultiSineTrajectory::acceleration(double t) const { return scaled(*this, t, 2); }

std::size_t sample_count(double duration, double dt) {
  if (!std::isfinite(duration) || duration <= 0.0) {
    throw Error(ErrorCode::usage, "duration must be a positive number of seconds, got " + shortest(duration));
  }
  if (!std::isfinite(dt) || dt <= 0.0) {
    throw Error(ErrorCode::usage, "dt must be a positive number of seconds, got " + shortest(dt));
  }
  const double ratio = duration / dt;
  if (!(ratio < static_cast<double>(max_sample_count) + 0.5)) {
    throw Error(ErrorCode::usage, "duration / dt gives more than " + std::to_string(max_sample_count) + " samples");
  }
  const long long n = std::llround(ratio);
  if (n < 2) {
    throw Error(ErrorCode::usage, "duration / dt must give at least 2 samples, got " + std::to_string(n));
  }
  return static_cast<std::size_t>(n);
}

Eigen::VectorXd gradient(const Eigen::VectorXd& values, double spacing) {
  const Eigen::Index n = values.size();
  assert(n >= 2 && "np.gradient needs at least two values");
  Eigen::VectorXd slope(n);
  slope[0] = (values[1] - values[0]) / spacing;
  for (Eigen::Index k = 1; k + 1 < n; ++k) {
    slope[k] = (values[k + 1] - values[k - 1]) / (2.0 * spacing);
  }
  slope[n - 1] = (values[n - 1] - values[n - 2]) / spacing;
  return slope;
}

double GaussianNoise::operator()() {
  if (spare_) {
    const double z = *spare_;
    spare_.reset();
    return z;
  }
  // The top 53 bits, shifted by half a unit, give a uniform number strictly inside (0, 1), so the
  // logarithm is always finite.
  const auto uniform = [this] { return (static_cast<double>(engine_() >> 11) + 0.5) * 0x1p-53; };
  const double u1 = uniform();
  const double u2 = uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * std::numbers::pi * u2;
  spare_ = radius * std::sin(angle);
  return radius * std::cos(angle);
}

}  // namespace gpcomp::sim
