// Tests of the log differentiation and zero-phase low-pass filters (gpcomp/dynamics/differentiation.hpp):
// exactness on polynomials up to the filter's order, the Savitzky-Golay weights, zero lag and the
// known attenuation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Core>

#include "gpcomp/dynamics/differentiation.hpp"
#include "gpcomp/runtime/error.hpp"

namespace {

using gpcomp::dynamics::differentiate;
using gpcomp::dynamics::DifferentiationMethod;
using gpcomp::dynamics::lowpass_zero_phase;
using gpcomp::dynamics::savitzky_golay_weights;

// Times 0, 0.01, ... with +-30 % jitter (or none).
Eigen::VectorXd times(int n, double h, double jitter) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  Eigen::VectorXd t(n);
  for (int k = 0; k < n; ++k) t[k] = k * h + (k > 0 && k + 1 < n ? u(rng) * h : 0.0);
  return t;
}

// A polynomial of the given degree in t, and its first two derivatives.
struct Poly {
  std::vector<double> c;
  double operator()(double t, int d) const {
    double s = 0.0;
    for (std::size_t p = static_cast<std::size_t>(d); p < c.size(); ++p) {
      double f = 1.0;
      for (int i = 0; i < d; ++i) f *= static_cast<double>(p - static_cast<std::size_t>(i));
      s += c[p] * f * std::pow(t, static_cast<double>(p) - d);
    }
    return s;
  }
};

void expect_exact(const DifferentiationMethod& method, const Poly& poly, double jitter) {
  const Eigen::VectorXd t = times(40, 0.01, jitter);
  Eigen::MatrixXd y(t.size(), 1);
  for (Eigen::Index k = 0; k < t.size(); ++k) y(k, 0) = poly(t[k], 0);
  for (int d = 1; d <= 2; ++d) {
    const Eigen::MatrixXd out = differentiate(t, y, d, method);
    for (Eigen::Index k = 0; k < t.size(); ++k) {
      const double expected = poly(t[k], d);
      EXPECT_NEAR(out(k, 0), expected, 1e-7 * (1.0 + std::abs(expected)))
          << method.to_string() << " derivative " << d << " at sample " << k << " jitter " << jitter;
    }
  }
}

TEST(Differentiation, CentralIsExactOnQuadraticsEndsIncludedEvenOnAnUnevenGrid) {
  const Poly quadratic{{0.3, -1.7, 2.9}};
  expect_exact(DifferentiationMethod::parse("central"), quadratic, 0.0);
  expect_exact(DifferentiationMethod::parse("central"), quadratic, 0.3);
}

TEST(Differentiation, CentralOnAUniformGridIsTheTextbookStencil) {
  const double h = 0.002;
  const Eigen::VectorXd t = times(5, h, 0.0);
  Eigen::MatrixXd y(5, 1);
  y << 0.1, 0.4, -0.2, 0.7, 0.3;
  const Eigen::MatrixXd d1 = differentiate(t, y, 1, {}), d2 = differentiate(t, y, 2, {});
  EXPECT_NEAR(d1(2, 0), (0.7 - 0.4) / (2 * h), 1e-9);
  EXPECT_NEAR(d2(2, 0), (0.7 - 2 * -0.2 + 0.4) / (h * h), 1e-6);
  EXPECT_NEAR(d1(0, 0), (-3 * 0.1 + 4 * 0.4 - -0.2) / (2 * h), 1e-9);  // one-sided, 2nd order
}

TEST(Differentiation, SavitzkyGolayIsExactOnPolynomialsUpToItsOrder) {
  expect_exact(DifferentiationMethod::parse("savgol:7:3"), Poly{{0.3, -1.7, 2.9, 40.0}}, 0.0);
  expect_exact(DifferentiationMethod::parse("savgol:7:3"), Poly{{0.3, -1.7, 2.9, 40.0}}, 0.3);
  expect_exact(DifferentiationMethod::parse("savgol:11:4"), Poly{{0.3, -1.7, 2.9, 40.0, -300.0}}, 0.2);
  expect_exact(DifferentiationMethod::parse("savgol:5:2"), Poly{{0.3, -1.7, 2.9}}, 0.0);
}

TEST(Differentiation, SavitzkyGolayWeightsAreTheClassicalOnes) {
  // Smoothing, window 5, quadratic: (-3, 12, 17, 12, -3) / 35.
  const Eigen::VectorXd w0 = savitzky_golay_weights(5, 2, 0, 2, 1.0);
  const double expected0[] = {-3, 12, 17, 12, -3};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(w0[i], expected0[i] / 35.0, 1e-14);
  // First derivative, window 5, quadratic: (-2, -1, 0, 1, 2) / (10 h).
  const double h = 0.01;
  const Eigen::VectorXd w1 = savitzky_golay_weights(5, 2, 1, 2, h);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(w1[i], (i - 2) / (10.0 * h), 1e-10);
  // Second derivative, window 5, quadratic: (2, -1, -2, -1, 2) / (7 h^2).
  const Eigen::VectorXd w2 = savitzky_golay_weights(5, 2, 2, 2, h);
  const double expected2[] = {2, -1, -2, -1, 2};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(w2[i], expected2[i] / (7.0 * h * h), 1e-8);
}

// Inside the log the symmetric filters have no lag: the derivative of A sin(w t) comes out as
// G(w) A w cos(w t) exactly, with the real gain G of the weights' frequency response.
TEST(Differentiation, NoLagInsideAndTheGainOfTheWeights) {
  const double h = 0.001, w = 2 * std::numbers::pi * 40.0;  // 40 Hz at 1 kHz
  const int n = 400;
  const Eigen::VectorXd t = times(n, h, 0.0);
  Eigen::MatrixXd y(n, 1);
  for (int k = 0; k < n; ++k) y(k, 0) = std::sin(w * t[k]);
  for (const char* spec : {"central", "savgol:21:3", "savgol:51:3"}) {
    const DifferentiationMethod method = DifferentiationMethod::parse(spec);
    const int width = method.min_samples();
    const Eigen::VectorXd weights = method.kind == DifferentiationMethod::Kind::central
                                        ? savitzky_golay_weights(3, 2, 1, 1, h)
                                        : savitzky_golay_weights(width, method.order, 1, width / 2, h);
    double gain = 0.0;  // sum_i w_i sin(w (i - c) h) / w
    for (int i = 0; i < width; ++i) gain += weights[i] * std::sin(w * (i - width / 2) * h) / w;
    const Eigen::MatrixXd d = differentiate(t, y, 1, method);
    for (int k = width; k < n - width; ++k) {
      EXPECT_NEAR(d(k, 0), gain * w * std::cos(w * t[k]), 1e-6 * w) << spec << " sample " << k;
    }
    EXPECT_LE(gain, 1.0 + 1e-12) << spec;
    if (std::string(spec) == "central") {
      EXPECT_NEAR(gain, std::sin(w * h) / (w * h), 1e-12);
    }
    if (std::string(spec) == "savgol:51:3") {
      EXPECT_LT(gain, 0.9) << "a 51 ms window flattens 40 Hz";
    }
  }
}

TEST(Differentiation, BadSpecsAndTooFewSamples) {
  for (const char* bad : {"savgol:4:2", "savgol:5:5", "savgol:5", "savgol:a:2", "spline", "savgol:1:0"}) {
    EXPECT_THROW(DifferentiationMethod::parse(bad), gpcomp::Error) << bad;
  }
  const Eigen::VectorXd t = times(10, 0.01, 0.0);
  const Eigen::MatrixXd y = Eigen::MatrixXd::Zero(10, 1);
  EXPECT_THROW(differentiate(t, y, 2, DifferentiationMethod::parse("savgol:5:1")), gpcomp::Error);  // order < 2
  EXPECT_THROW(differentiate(t, y, 1, DifferentiationMethod::parse("savgol:11:2")), gpcomp::Error);  // 10 < 11
  EXPECT_NO_THROW(differentiate(t, y, 1, DifferentiationMethod::parse("savgol:9:2")));
}

// ---------------------------------------------------------------- low-pass

double interior_gain(double f, double fs, double fc) {
  const int n = static_cast<int>(40 * fs / std::min(f, fc));
  Eigen::MatrixXd y(n, 1);
  for (int k = 0; k < n; ++k) y(k, 0) = std::sin(2 * std::numbers::pi * f * k / fs);
  const Eigen::MatrixXd out = lowpass_zero_phase(y, fs, fc);
  // Zero phase: out = G y sample by sample in the interior; G by least squares there.
  double num = 0.0, den = 0.0, residual = 0.0;
  for (int k = n / 4; k < 3 * n / 4; ++k) num += out(k, 0) * y(k, 0), den += y(k, 0) * y(k, 0);
  const double gain = num / den;
  for (int k = n / 4; k < 3 * n / 4; ++k) residual = std::max(residual, std::abs(out(k, 0) - gain * y(k, 0)));
  EXPECT_LT(residual, 1e-6) << "phase lag at " << f << " Hz";
  return gain;
}

TEST(Lowpass, GainIsTheSquaredButterworthResponseWithZeroPhase) {
  const double fs = 1000.0, fc = 20.0;
  const auto expected = [&](double f) {
    const double r = std::tan(std::numbers::pi * f / fs) / std::tan(std::numbers::pi * fc / fs);
    return 1.0 / (1.0 + r * r * r * r);
  };
  EXPECT_NEAR(interior_gain(fc, fs, fc), 0.5, 1e-6);
  for (double f : {2.0, 10.0, 40.0, 80.0}) EXPECT_NEAR(interior_gain(f, fs, fc), expected(f), 1e-6) << f << " Hz";
}

TEST(Lowpass, ConstantsAndRampsPassEndsIncluded) {
  const int n = 500;
  Eigen::MatrixXd y(n, 2);
  for (int k = 0; k < n; ++k) y(k, 0) = 2.5, y(k, 1) = 0.3 + 0.01 * k;
  const Eigen::MatrixXd out = lowpass_zero_phase(y, 1000.0, 25.0);
  for (int k = 0; k < n; ++k) {
    EXPECT_NEAR(out(k, 0), 2.5, 1e-12);
    EXPECT_NEAR(out(k, 1), y(k, 1), 1e-6) << k;
  }
  EXPECT_THROW(lowpass_zero_phase(y, 1000.0, 500.0), gpcomp::Error);  // not below Nyquist
  EXPECT_THROW(lowpass_zero_phase(y, 1000.0, 0.0), gpcomp::Error);
}

}  // namespace
