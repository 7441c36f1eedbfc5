// A synthetic n-link residual dataset of the size of real logs (issue 6's SARCOS-sized benchmark:
// 7 links, 21 inputs, 44,484 rows).
//
// A planar chain of revolute joints (axes z, gravity -9.81 m/s^2 along y: a vertical plane) as
// two URDFs evaluated by KDL (gpcomp_dynamics): the nominal one, and the "true" one with link
// masses off by 15 sin(i) %, centres of mass moved along the link, and a 0.8 kg payload on the
// tip. The true torque adds joint friction, b_i dq_i + c_i tanh(dq_i / 0.02). Each joint follows
// q_i(t) = sum_k a_ik sin(2 pi f_ik t + phi_ik) (three sines, f in 0.05 .. 0.5 Hz, seeded), sampled
// at `rate` Hz, so rows are a time series like a robot log; dq and ddq are the exact derivatives.
//   residual_i = tau_true_i + friction_i + ripple sin(3 q_i) - tau_nominal_i + e_i
// where the ripple (0 unless asked for) stands for what a real arm has and no rigid-body or
// friction term holds (a gear's torque ripple, a cable's pull): the rbd basis cannot fit it.
// with e_i noise of standard deviation `noise`: white, or, with noise_correlation = TAU > 0, a
// Gauss-Markov (Ornstein-Uhlenbeck) process sampled at the rows, e_i(k) = a e_i(k-1) +
// sqrt(1 - a^2) noise w_i(k), a = exp(-1 / (rate TAU)), started stationary: correlation
// exp(-|t - t'| / TAU) in time, as the residual of a densely logged robot has.
//
// With `urdf` set, the robot is that URDF's chain (root to only leaf, e.g. datasets/urdf/ur5e.urdf)
// instead: the nominal model is the URDF with gravity (0, 0, -9.81); the "true" one is the same
// arm 8 % heavier (every mass and inertia, so tau scales by 1.08: the torques are linear in them)
// mounted 2 degrees off level (gravity turned about the base x axis), with the same friction.
#pragma once

#include <cstdint>
#include <string>

namespace gpcomp::tools {

struct ChainDatasetOptions {
  int links = 7;
  long rows = 44484;
  double rate = 100.0;    // [Hz]
  double noise = 0.01;    // [N m]
  double noise_correlation = 0.0;  // [s], TAU; 0: white noise
  double ripple = 0.0;    // [N m], amplitude of ripple sin(3 q_i) on every joint
  std::uint64_t seed = 1;
  std::string urdf;       // empty: the planar chain of `links` links; else this robot (links unused)
};

// The URDF text of the chain: nominal (true_model = false) or true.
std::string chain_urdf(int links, bool true_model);

// The CSV text: columns t, q_1.., dq_1.., ddq_1.., residual_1.. (after a "# " comment line `command`).
std::string chain_dataset_csv(const ChainDatasetOptions& options, const std::string& command);

}  // namespace gpcomp::tools
