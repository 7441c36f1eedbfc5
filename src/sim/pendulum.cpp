#include "gpcomp/sim/pendulum.hpp"

#include <cmath>

namespace gpcomp::sim {

double PendulumModel::inverse_dynamics(double q, double dq, double ddq) const {
  return inertia() * ddq + viscous_friction * dq + mass * gravity * length * std::sin(q);
}

double PendulumModel::forward_dynamics(double q, double dq, double tau) const {
  return (tau - viscous_friction * dq - mass * gravity * length * std::sin(q)) / inertia();
}

PendulumModel true_pendulum() { return PendulumModel{.mass = 1.0, .length = 0.5, .gravity = 9.81, .viscous_friction = 0.2}; }

PendulumModel nominal_pendulum() {
  return PendulumModel{.mass = 0.9, .length = 0.45, .gravity = 9.81, .viscous_friction = 0.0};
}

double pendulum_unmodelled_torque(const PendulumModel& plant, const PendulumModel& nominal, double q, double dq,
                                  double ddq) {
  return (plant.inertia() - nominal.inertia()) * ddq + (plant.viscous_friction - nominal.viscous_friction) * dq +
         (plant.mass * plant.length - nominal.mass * nominal.length) * plant.gravity * std::sin(q);
}

}  // namespace gpcomp::sim
