#include "gpcomp/sim/planar2.hpp"

#include <algorithm>
#include <cmath>

namespace gpcomp::sim {
namespace {

// The three inertial constants of the mass matrix (see planar2.hpp).
struct InertialConstants {
  double a1;
  double a2;
  double a3;
};

InertialConstants inertial_constants(const Planar2Model& arm) {
  const double m1 = arm.link_mass[0], m2 = arm.link_mass[1], mp = arm.payload_mass;
  const double l1 = arm.link_length[0], l2 = arm.link_length[1];
  const double lc1 = arm.com_distance[0], lc2 = arm.com_distance[1];
  const double i1 = arm.link_inertia[0], i2 = arm.link_inertia[1];
  return InertialConstants{
      .a1 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2) + mp * (l1 * l1 + l2 * l2),
      .a2 = m2 * l1 * lc2 + mp * l1 * l2,
      .a3 = i2 + m2 * lc2 * lc2 + mp * l2 * l2,
  };
}

}  // namespace

Eigen::Matrix2d Planar2Model::mass_matrix(const Eigen::Vector2d& q) const {
  const auto [a1, a2, a3] = inertial_constants(*this);
  const double c2 = std::cos(q[1]);
  Eigen::Matrix2d m;
  m << a1 + 2.0 * a2 * c2, a3 + a2 * c2,  //
      a3 + a2 * c2, a3;
  return m;
}

Eigen::Vector2d Planar2Model::coriolis_centrifugal(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) const {
  const double a2_s2 = inertial_constants(*this).a2 * std::sin(q[1]);
  return Eigen::Vector2d(-a2_s2 * (2.0 * dq[0] * dq[1] + dq[1] * dq[1]), a2_s2 * dq[0] * dq[0]);
}

Eigen::Vector2d Planar2Model::gravity_torque(const Eigen::Vector2d& q) const {
  const double m1 = link_mass[0], m2 = link_mass[1], mp = payload_mass;
  const double l1 = link_length[0], l2 = link_length[1];
  const double lc1 = com_distance[0], lc2 = com_distance[1];
  // dV/dq of V = g (m1 y_c1 + m2 y_c2 + mp y_tip); the outer term is the weight carried by joint 2.
  const double outer = (m2 * lc2 + mp * l2) * gravity * std::cos(q[0] + q[1]);
  return Eigen::Vector2d((m1 * lc1 + m2 * l1 + mp * l1) * gravity * std::cos(q[0]) + outer, outer);
}

Eigen::Vector2d Planar2Model::friction_torque(const Eigen::Vector2d& dq) const {
  // tanh(dq / v_c) is a smooth sign: a true sign() would make the dynamics discontinuous at dq = 0.
  Eigen::Vector2d f;
  for (int i = 0; i < 2; ++i) {
    f[i] = viscous_friction[i] * dq[i] + coulomb_friction[i] * std::tanh(dq[i] / coulomb_velocity_scale);
  }
  return f;
}

Eigen::Vector2d Planar2Model::inverse_dynamics(const Eigen::Vector2d& q, const Eigen::Vector2d& dq,
                                               const Eigen::Vector2d& ddq) const {
  const Eigen::Matrix2d m = mass_matrix(q);
  const Eigen::Vector2d bias = coriolis_centrifugal(q, dq) + gravity_torque(q) + friction_torque(dq);
  return Eigen::Vector2d(m(0, 0) * ddq[0] + m(0, 1) * ddq[1] + bias[0], m(1, 0) * ddq[0] + m(1, 1) * ddq[1] + bias[1]);
}

Eigen::Vector2d Planar2Model::forward_dynamics(const Eigen::Vector2d& q, const Eigen::Vector2d& dq,
                                               const Eigen::Vector2d& tau) const {
  const Eigen::Matrix2d m = mass_matrix(q);
  const Eigen::Vector2d rhs = tau - coriolis_centrifugal(q, dq) - gravity_torque(q) - friction_torque(dq);
  // Cramer's rule: M is symmetric positive definite, so the determinant is positive.
  const double det = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
  return Eigen::Vector2d((m(1, 1) * rhs[0] - m(0, 1) * rhs[1]) / det, (m(0, 0) * rhs[1] - m(1, 0) * rhs[0]) / det);
}

double Planar2Model::kinetic_energy(const Eigen::Vector2d& q, const Eigen::Vector2d& dq) const {
  return 0.5 * dq.dot(mass_matrix(q) * dq);
}

double Planar2Model::potential_energy(const Eigen::Vector2d& q) const {
  const double s1 = std::sin(q[0]), s12 = std::sin(q[0] + q[1]);
  const double l1 = link_length[0];
  const double y_com1 = com_distance[0] * s1;
  const double y_com2 = l1 * s1 + com_distance[1] * s12;
  const double y_tip = l1 * s1 + link_length[1] * s12;
  return gravity * (link_mass[0] * y_com1 + link_mass[1] * y_com2 + payload_mass * y_tip);
}

int planar2_substep_count(double dt) {
  // The small allowance keeps 0.005 / 0.0005 = 10.000000000000002 at 10 substeps.
  return std::max(1, static_cast<int>(std::ceil(dt / planar2_max_integration_step - 1e-9)));
}

void integrate_planar2(const Planar2Model& plant, const Eigen::Vector2d& tau, double dt, Eigen::Vector2d& q,
                       Eigen::Vector2d& dq) {
  const int substeps = planar2_substep_count(dt);
  const double h = dt / substeps;
  for (int i = 0; i < substeps; ++i) {
    dq += plant.forward_dynamics(q, dq, tau) * h;
    q += dq * h;
  }
}

Planar2Model uniform_link_planar2(const Eigen::Vector2d& link_mass, const Eigen::Vector2d& link_length,
                                  double payload_mass) {
  Planar2Model arm;
  arm.link_mass = link_mass;
  arm.link_length = link_length;
  arm.com_distance = 0.5 * link_length;
  arm.link_inertia = link_mass.cwiseProduct(link_length.cwiseAbs2()) / 12.0;
  arm.payload_mass = payload_mass;
  return arm;
}

Planar2Model true_planar2() {
  Planar2Model arm = uniform_link_planar2(Eigen::Vector2d(2.0, 1.5), Eigen::Vector2d(0.5, 0.4), 0.3);
  arm.viscous_friction = Eigen::Vector2d(0.3, 0.2);
  arm.coulomb_friction = Eigen::Vector2d(0.5, 0.3);
  return arm;
}

Planar2Model nominal_planar2() {
  return uniform_link_planar2(Eigen::Vector2d(1.8, 1.275), Eigen::Vector2d(0.48, 0.42), 0.0);
}

}  // namespace gpcomp::sim
