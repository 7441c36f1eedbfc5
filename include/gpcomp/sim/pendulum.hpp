// A 1-DOF rotary pendulum: a point mass m on a massless rod of length l, with viscous friction b.
//
//   I ddq + b dq + m g l sin(q) = tau,      I = m l^2,   q = 0 hanging straight down
//
// The same struct describes the true plant (true_pendulum(): m = 1, l = 0.5, b = 0.2) and the
// nominal model a controller is designed on (nominal_pendulum(): m0 = 0.9, l0 = 0.45, b0 = 0),
// whose inverse dynamics is tau_nom(q, ddq) = m0 l0^2 ddq + m0 g l0 sin(q). The torque the nominal
// model misses is then
//
//   d(q, dq, ddq) = (I - I0) ddq + b dq + (m l - m0 l0) g sin(q).
#pragma once

namespace gpcomp::sim {

struct PendulumModel {
  double mass = 1.0;              // m  [kg]
  double length = 0.5;            // l  [m]
  double gravity = 9.81;          // g  [m/s^2]
  double viscous_friction = 0.2;  // b  [N m s/rad]

  double inertia() const { return mass * length * length; }

  // tau = I ddq + b dq + m g l sin(q)
  double inverse_dynamics(double q, double dq, double ddq) const;
  // ddq = (tau - b dq - m g l sin(q)) / I
  double forward_dynamics(double q, double dq, double tau) const;
};

PendulumModel true_pendulum();
PendulumModel nominal_pendulum();

// The torque nominal.inverse_dynamics misses on the true plant, in closed form (see above).
double pendulum_unmodelled_torque(const PendulumModel& plant, const PendulumModel& nominal, double q,
                                  double dq, double ddq);

}  // namespace gpcomp::sim
