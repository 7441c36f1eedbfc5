#include "gpcomp/dynamics/differentiation.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <string_view>

#include <Eigen/Cholesky>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::dynamics {
namespace {

[[noreturn]] void usage(const std::string& what) { throw Error(ErrorCode::usage, what); }

bool parse_int(std::string_view text, int& value) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size();
}

double factorial(int k) {
  double f = 1.0;
  for (int i = 2; i <= k; ++i) f *= i;
  return f;
}

// Weights w (size m) with sum_i w_i y(tau_i) = d^derivative/dtau^derivative of the least-squares
// polynomial of degree `order` through (tau_i, y_i), at tau = 0. With m = order + 1 the
// polynomial interpolates (Lagrange).
Eigen::VectorXd local_polynomial_weights(const Eigen::VectorXd& tau, int order, int derivative) {
  const Eigen::Index m = tau.size();
  Eigen::MatrixXd a(m, order + 1);
  for (Eigen::Index i = 0; i < m; ++i) {
    double power = 1.0;
    for (int p = 0; p <= order; ++p, power *= tau[i]) a(i, p) = power;
  }
  // c = (A'A)^-1 A' y; the derivative at 0 is derivative! c_derivative. The offsets are scaled to
  // about [-1, 1] by the caller, so the normal equations are well conditioned for small orders.
  const Eigen::MatrixXd ata = a.transpose() * a;
  const Eigen::VectorXd e = Eigen::VectorXd::Unit(order + 1, derivative);
  const Eigen::VectorXd row = ata.ldlt().solve(e);
  return factorial(derivative) * (a * row);
}

}  // namespace

DifferentiationMethod DifferentiationMethod::parse(const std::string& text) {
  if (text == "central") return {};
  const std::string_view prefix = "savgol:";
  if (text.rfind(prefix, 0) == 0) {
    const std::string_view rest = std::string_view(text).substr(prefix.size());
    const std::size_t colon = rest.find(':');
    DifferentiationMethod m;
    m.kind = Kind::savitzky_golay;
    if (colon == std::string_view::npos || !parse_int(rest.substr(0, colon), m.window) ||
        !parse_int(rest.substr(colon + 1), m.order)) {
      usage("differentiation '" + text + "': expected savgol:W:P with integers W (window) and P (order)");
    }
    if (m.window < 3 || m.window % 2 == 0) usage("differentiation '" + text + "': the window W must be odd and at least 3");
    if (m.order < 1 || m.order >= m.window) usage("differentiation '" + text + "': the order P must be at least 1 and below W");
    return m;
  }
  usage("unknown differentiation '" + text + "' (expected central or savgol:W:P)");
}

std::string DifferentiationMethod::to_string() const {
  if (kind == Kind::central) return "central";
  return "savgol:" + std::to_string(window) + ":" + std::to_string(order);
}

int DifferentiationMethod::min_samples() const { return kind == Kind::central ? 3 : window; }

Eigen::VectorXd savitzky_golay_weights(int window, int order, int derivative, int position, double h) {
  if (window < 1 || order < 0 || order >= window || derivative < 0 || derivative > order || position < 0 ||
      position >= window || !(h > 0.0)) {
    usage("savitzky_golay_weights: bad arguments");
  }
  const double half = std::max(1.0, 0.5 * (window - 1));
  Eigen::VectorXd tau(window);
  for (int i = 0; i < window; ++i) tau[i] = (i - position) / half;
  return local_polynomial_weights(tau, order, derivative) / std::pow(half * h, derivative);
}

Eigen::MatrixXd differentiate(const Eigen::VectorXd& t, const Eigen::MatrixXd& y, int derivative,
                              const DifferentiationMethod& method) {
  if (derivative != 1 && derivative != 2) usage("only first and second derivatives are supported");
  if (t.size() != y.rows()) usage("differentiate: " + std::to_string(t.size()) + " times for " + std::to_string(y.rows()) + " samples");
  const int width = method.kind == DifferentiationMethod::Kind::central ? 3 : method.window;
  const int order = method.kind == DifferentiationMethod::Kind::central ? 2 : method.order;
  if (order < derivative) {
    usage("differentiation " + method.to_string() + " fits polynomials of degree " + std::to_string(order) +
          ", too low for derivative " + std::to_string(derivative) + " (use P >= " + std::to_string(derivative) + ")");
  }
  const Eigen::Index n = t.size();
  if (n < width) {
    usage("differentiation " + method.to_string() + " needs at least " + std::to_string(width) + " samples, got " +
          std::to_string(n));
  }
  Eigen::MatrixXd out(n, y.cols());
  Eigen::VectorXd tau(width);
  const Eigen::Index half_width = width / 2;
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index start = std::clamp<Eigen::Index>(k - half_width, 0, n - width);
    // Offsets scaled by half the window's span, for conditioning.
    const double scale = std::max(0.5 * (t[start + width - 1] - t[start]), 1e-300);
    for (Eigen::Index i = 0; i < width; ++i) tau[i] = (t[start + i] - t[k]) / scale;
    const Eigen::VectorXd w = local_polynomial_weights(tau, order, derivative) / std::pow(scale, derivative);
    out.row(k) = w.transpose() * y.middleRows(start, width);
  }
  return out;
}

Eigen::MatrixXd lowpass_zero_phase(const Eigen::MatrixXd& y, double sample_rate, double cutoff) {
  if (!(sample_rate > 0.0) || !std::isfinite(sample_rate)) usage("low-pass: the sample rate must be positive");
  if (!(cutoff > 0.0) || !(cutoff < 0.5 * sample_rate)) {
    usage("low-pass cutoff " + std::to_string(cutoff) + " Hz must be positive and below half the sample rate (" +
          std::to_string(0.5 * sample_rate) + " Hz)");
  }
  const Eigen::Index n = y.rows();
  if (n < 2) usage("low-pass needs at least 2 samples");
  // Bilinear transform of the prewarped analogue Butterworth 1 / (s^2 + sqrt2 s + 1).
  const double k = std::tan(std::numbers::pi * cutoff / sample_rate);
  const double norm = 1.0 / (1.0 + std::numbers::sqrt2 * k + k * k);
  const double b0 = k * k * norm, b1 = 2.0 * b0, b2 = b0;
  const double a1 = 2.0 * (k * k - 1.0) * norm, a2 = (1.0 - std::numbers::sqrt2 * k + k * k) * norm;
  const Eigen::Index pad = std::min<Eigen::Index>(n - 1, std::max<Eigen::Index>(9, static_cast<Eigen::Index>(std::ceil(3.0 * sample_rate / cutoff))));

  // One pass of the transposed direct form II, starting in steady state for the first input.
  const auto pass = [&](Eigen::VectorXd& x) {
    double z1 = (1.0 - b0) * x[0], z2 = (b2 - a2) * x[0];
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double in = x[i];
      const double out = b0 * in + z1;
      z1 = b1 * in - a1 * out + z2;
      z2 = b2 * in - a2 * out;
      x[i] = out;
    }
  };
  Eigen::MatrixXd out(n, y.cols());
  Eigen::VectorXd x(n + 2 * pad);
  for (Eigen::Index c = 0; c < y.cols(); ++c) {
    const auto col = y.col(c);
    // Odd reflection about both end points keeps the local slope across the ends.
    for (Eigen::Index i = 0; i < pad; ++i) {
      x[i] = 2.0 * col[0] - col[pad - i];
      x[pad + n + i] = 2.0 * col[n - 1] - col[n - 2 - i];
    }
    x.segment(pad, n) = col;
    pass(x);
    x.reverseInPlace();
    pass(x);
    x.reverseInPlace();
    out.col(c) = x.segment(pad, n);
  }
  return out;
}

}  // namespace gpcomp::dynamics
