// Derivatives of sampled joint signals and zero-phase low-pass filtering, for turning robot logs
// (positions, sometimes velocities) into the velocities and accelerations the residual needs.
//
//   central          local quadratic through 3 samples: (k-1, k, k+1) inside, (0, 1, 2) and
//                    (n-3, n-2, n-1) at the ends. On a uniform grid of step h
//                      dy_k  = (y_k+1 - y_k-1) / (2 h)
//                      ddy_k = (y_k+1 - 2 y_k + y_k-1) / h^2
//                    On an uneven grid the same Lagrange quadratic through the 3 actual times.
//                    Exact for polynomials up to degree 2. White noise of standard deviation s on
//                    y gives s / (sqrt 2 h) on dy and sqrt(6) s / h^2 on ddy inside.
//   savgol:W:P       Savitzky-Golay: the least-squares polynomial of degree P through the W
//                    (odd) samples centred on k, differentiated at t_k; near the ends the window
//                    is the first (last) W samples and the polynomial is evaluated off-centre
//                    (scipy's mode = "interp"). Exact for polynomials up to degree P. Uses the
//                    actual sample times, so an uneven grid is handled.
//
// Inside the log both are symmetric FIR filters on a uniform grid: zero phase, so no lag. What
// they trade is noise against bias: a wider window (or a lower cutoff) averages the noise down and
// also flattens the true motion's fast content (docs/how-to/robot-log.md has measured figures). At the ends
// the stencils are one-sided: there they are noisier and not zero-phase.
//
//   lowpass          2nd-order Butterworth (bilinear transform with prewarping) run forwards and
//                    then backwards (filtfilt): zero phase, gain
//                      |H(f)|^2 = 1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^4)
//                    so 0.5 (-6 dB) at the cutoff fc and 1 at DC. The ends are padded by odd
//                    reflection (3 fs / fc samples, at most n - 1) and the filter starts in steady
//                    state, as scipy's filtfilt does with a longer pad.
#pragma once

#include <string>

#include <Eigen/Core>

namespace gpcomp::dynamics {

struct DifferentiationMethod {
  enum class Kind { central, savitzky_golay };
  Kind kind = Kind::central;
  int window = 3;  // W, odd (savitzky_golay)
  int order = 2;   // P (savitzky_golay)

  // "central" or "savgol:W:P" (W odd >= 3, 1 <= P < W). Throws gpcomp::Error (usage).
  static DifferentiationMethod parse(const std::string& text);
  std::string to_string() const;
  // Samples a signal needs for this method: 3 (central) or W.
  int min_samples() const;
};

// Derivative number `derivative` (1 or 2) of every column of y, sampled at times t (strictly
// increasing, t.size() == y.rows()). Throws gpcomp::Error (usage) for a derivative the method
// cannot give (savgol with P < derivative), too few samples, or mismatched sizes.
Eigen::MatrixXd differentiate(const Eigen::VectorXd& t, const Eigen::MatrixXd& y, int derivative,
                              const DifferentiationMethod& method);

// Zero-phase 2nd-order Butterworth low-pass of every column of y, sampled at rate sample_rate
// [Hz], cutoff [Hz] below sample_rate / 2. Needs at least 2 rows. Throws gpcomp::Error (usage).
Eigen::MatrixXd lowpass_zero_phase(const Eigen::MatrixXd& y, double sample_rate, double cutoff);

// The Savitzky-Golay weights w such that sum_i w_i y_(start + i) is the derivative of the given
// order at offset `position` (0 .. W-1) of a window of W samples of uniform step h.
Eigen::VectorXd savitzky_golay_weights(int window, int order, int derivative, int position, double h);

}  // namespace gpcomp::dynamics
