// A 2-link planar arm in a vertical plane (gravity along -y), with a point payload at the tip.
//
// q1 is link 1's angle from the horizontal, q2 link 2's angle relative to link 1. Link i has mass
// m_i, length l_i, centre of mass at lc_i along the link and inertia I_i about its centre of mass;
// the payload mp sits at the tip of link 2. With c2 = cos q2, s2 = sin q2, c1 = cos q1,
// c12 = cos(q1 + q2), the Euler-Lagrange equations give
//
//   M(q) ddq + C(q, dq) dq + g(q) + f(dq) = tau
//
//   M(q)     = [a1 + 2 a2 c2,  a3 + a2 c2;  a3 + a2 c2,  a3]
//   C dq     = [-a2 s2 (2 dq1 dq2 + dq2^2),  a2 s2 dq1^2]
//   g(q)     = [(m1 lc1 + m2 l1 + mp l1) g c1 + (m2 lc2 + mp l2) g c12,  (m2 lc2 + mp l2) g c12]
//   f_i(dq)  = b_i dq_i + fc_i tanh(dq_i / v_c)         (viscous + smoothed Coulomb friction)
//
//   a1 = I1 + I2 + m1 lc1^2 + m2 (l1^2 + lc2^2) + mp (l1^2 + l2^2)
//   a2 = m2 l1 lc2 + mp l1 l2
//   a3 = I2 + m2 lc2^2 + mp l2^2
//
// from T = 1/2 dq' M dq (translation of both centres of mass and the payload, plus rotation
// I1 dq1^2 / 2 + I2 (dq1 + dq2)^2 / 2) and V = g (m1 y_c1 + m2 y_c2 + mp y_tip).
//
// true_planar2() is the simulated plant; nominal_planar2() is the controller's model: lighter links,
// slightly wrong lengths, no payload, no friction.
#pragma once

#include <Eigen/Core>

namespace gpcomp::sim {

struct Planar2Model {
  Eigen::Vector2d link_mass = Eigen::Vector2d::Zero();         // m1, m2   [kg]
  Eigen::Vector2d link_length = Eigen::Vector2d::Zero();       // l1, l2   [m]
  Eigen::Vector2d com_distance = Eigen::Vector2d::Zero();      // lc1, lc2 [m], from the joint along the link
  Eigen::Vector2d link_inertia = Eigen::Vector2d::Zero();      // I1, I2   [kg m^2], about the centre of mass
  double payload_mass = 0.0;                                   // mp       [kg], at the tip of link 2
  double gravity = 9.81;                                       // g        [m/s^2]
  Eigen::Vector2d viscous_friction = Eigen::Vector2d::Zero();  // b1, b2   [N m s/rad]
  Eigen::Vector2d coulomb_friction = Eigen::Vector2d::Zero();  // fc1, fc2 [N m]
  double coulomb_velocity_scale = 0.01;                        // v_c      [rad/s], width of the smooth sign

  Eigen::Matrix2d mass_matrix(const Eigen::Vector2d& q) const;
  // C(q, dq) dq
  Eigen::Vector2d coriolis_centrifugal(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) const;
  Eigen::Vector2d gravity_torque(const Eigen::Vector2d& q) const;
  Eigen::Vector2d friction_torque(const Eigen::Vector2d& dq) const;

  // tau = M ddq + C dq + g + f
  Eigen::Vector2d inverse_dynamics(const Eigen::Vector2d& q, const Eigen::Vector2d& dq,
                                   const Eigen::Vector2d& ddq) const;
  // ddq = M^-1 (tau - C dq - g - f)
  Eigen::Vector2d forward_dynamics(const Eigen::Vector2d& q, const Eigen::Vector2d& dq,
                                   const Eigen::Vector2d& tau) const;

  // T = 1/2 dq' M dq and V = g (m1 y_c1 + m2 y_c2 + mp y_tip), for energy checks.
  double kinetic_energy(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) const;
  double potential_energy(const Eigen::Vector2d& q) const;
};

// Advances the plant by dt under a constant torque (zero-order hold), in n = ceil(dt / max_step)
// equal semi-implicit Euler substeps h = dt / n:
//
//   dq += forward_dynamics(q, dq, tau) h,   q += dq h
//
// Why the substeps: the smooth Coulomb term has slope fc / v_c = 50 N m s/rad at dq = 0, and one
// explicit step of 5 ms through it would overshoot (h |eig(M^-1 df/ddq)| reaches about 6 > 2), so the
// velocity would chatter around zero. At h <= 0.5 ms that product stays below 0.6.
inline constexpr double planar2_max_integration_step = 0.0005;  // [s]
int planar2_substep_count(double dt);
void integrate_planar2(const Planar2Model& plant, const Eigen::Vector2d& tau, double dt, Eigen::Vector2d& q,
                       Eigen::Vector2d& dq);

// Uniform links (lc = l / 2, I = m l^2 / 12) with the given masses, lengths and payload; no friction.
Planar2Model uniform_link_planar2(const Eigen::Vector2d& link_mass, const Eigen::Vector2d& link_length,
                                  double payload_mass);

// m = [2.0, 1.5] kg, l = [0.5, 0.4] m, uniform links, mp = 0.3 kg, b = [0.3, 0.2], fc = [0.5, 0.3].
Planar2Model true_planar2();
// m = [1.8, 1.275] kg (-10 %, -15 %), l = [0.48, 0.42] m, uniform links, no payload, no friction.
Planar2Model nominal_planar2();

}  // namespace gpcomp::sim
