#include "plant_loop.hpp"

#include <utility>

#include "gpcomp/sim/pendulum.hpp"
#include "gpcomp/sim/planar2.hpp"
#include "gpcomp/table/table.hpp"

namespace gpcomp::sim::detail {
namespace {

Plant make_pendulum(const InverseDynamics& nominal, double payload) {
  PendulumModel plant = true_pendulum();
  plant.mass += payload;
  const auto id = [](const PendulumModel& m) {
    return [m](const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& a) {
      return Eigen::VectorXd::Constant(1, m.inverse_dynamics(q[0], dq[0], a[0]));
    };
  };
  return {1, nominal ? nominal : id(nominal_pendulum()), id(plant),
          [plant](const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& tau) {
            return Eigen::VectorXd::Constant(1, plant.forward_dynamics(q[0], dq[0], tau[0]));
          },
          [plant](const Eigen::VectorXd& tau, double dt, Eigen::VectorXd& q, Eigen::VectorXd& dq) {
            dq[0] += plant.forward_dynamics(q[0], dq[0], tau[0]) * dt;  // semi-implicit Euler
            q[0] += dq[0] * dt;
          }};
}

// Element by element: GCC 12 warns falsely (-Warray-bounds) on Vector2d -> VectorXd copies.
Eigen::VectorXd dynamic_copy(const Eigen::Vector2d& v) {
  Eigen::VectorXd out(2);
  out[0] = v[0];
  out[1] = v[1];
  return out;
}

Eigen::Vector2d fixed_copy(const Eigen::VectorXd& v) { return Eigen::Vector2d(v[0], v[1]); }

Plant make_planar2(const InverseDynamics& nominal, double payload) {
  Planar2Model plant = true_planar2();
  plant.payload_mass += payload;
  const auto id = [](const Planar2Model& m) {
    return [m](const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& a) {
      return dynamic_copy(m.inverse_dynamics(fixed_copy(q), fixed_copy(dq), fixed_copy(a)));
    };
  };
  return {2, nominal ? nominal : id(nominal_planar2()), id(plant),
          [plant](const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& tau) {
            return dynamic_copy(plant.forward_dynamics(fixed_copy(q), fixed_copy(dq), fixed_copy(tau)));
          },
          [plant](const Eigen::VectorXd& tau, double dt, Eigen::VectorXd& q, Eigen::VectorXd& dq) {
            Eigen::Vector2d q2 = fixed_copy(q), dq2 = fixed_copy(dq);
            integrate_planar2(plant, fixed_copy(tau), dt, q2, dq2);
            for (int j = 0; j < 2; ++j) {
              q[j] = q2[j];
              dq[j] = dq2[j];
            }
          }};
}

}  // namespace

Plant make_plant(SimulatedPlant which, const InverseDynamics& nominal, double payload) {
  return which == SimulatedPlant::pendulum ? make_pendulum(nominal, payload) : make_planar2(nominal, payload);
}

Reference analytic_reference(const MultiSineTrajectory& trajectory) {
  return [trajectory](std::size_t, double t) {
    return ReferencePoint{trajectory.position(t), trajectory.velocity(t), trajectory.acceleration(t)};
  };
}

PlantState starting_state(SimulatedPlant which, const ReferencePoint& reference_at_zero) {
  if (which == SimulatedPlant::planar2) return {reference_at_zero.q, reference_at_zero.dq};
  const Eigen::Index n = reference_at_zero.q.size();
  return {Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n)};
}

Eigen::VectorXd commanded_acceleration(const PdGains& gains, const LoopStep& step) {
  const ReferencePoint& r = step.reference;
  return r.ddq + gains.kd * (r.dq - step.state.dq) + gains.kp * (r.q - step.state.q);
}

void run_plant_loop(const Reference& reference, std::size_t steps, double dt, PlantState start, PlantRun& run) {
  PlantState state = std::move(start);
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    const LoopStep step{k, t, reference(k, t), state};
    const AppliedTorque applied = run.control(step);
    applied.plant.step(applied.tau, dt, state.q, state.dq);
    run.record(step, applied, state);
  }
}

std::string joint_column(const char* quantity, int j) { return table::joint_column(quantity, j + 1); }

}  // namespace gpcomp::sim::detail
