// Private to gpcomp_sim: the computed-torque loop that both the data sets (dataset_generation.cpp)
// and the closed-loop runs (closed_loop.cpp) drive, and the two plants it drives.
//
// At each step k < steps the loop takes t = k dt and the reference at t, asks the run for the
// torque (PlantRun::control), holds it over dt on the plant the run names, and hands the run the
// step with the state after it (PlantRun::record). What differs between the data sets and the
// closed loop, how the torque is chosen and what is kept, is the run's.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

#include <Eigen/Core>

#include "gpcomp/sim/dataset_generation.hpp"
#include "gpcomp/sim/trajectory.hpp"

namespace gpcomp::sim::detail {

// A simulated plant of `joints` joints (every vector has that many entries): the controller's
// nominal model, the true plant's inverse and forward dynamics, and one control period of the true
// plant under a held torque (pendulum: one semi-implicit Euler step; planar2: integrate_planar2).
struct Plant {
  int joints = 0;
  InverseDynamics nominal_id;
  InverseDynamics true_id;
  // The realised acceleration under a torque (the true plant's forward dynamics).
  std::function<Eigen::VectorXd(const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& tau)>
      acceleration;
  std::function<void(const Eigen::VectorXd& tau, double dt, Eigen::VectorXd& q, Eigen::VectorXd& dq)> step;
};

// The true plant with `payload` kg more at the tool (the pendulum's bob is a point mass at l, so
// the payload adds to it); the controller's model is `nominal`, or the analytic one when empty.
Plant make_plant(SimulatedPlant which, const InverseDynamics& nominal, double payload = 0.0);

// Joint positions and velocities.
struct PlantState {
  Eigen::VectorXd q, dq;
};

// The reference at one step: position, velocity and acceleration.
struct ReferencePoint {
  Eigen::VectorXd q, dq, ddq;
};
using Reference = std::function<ReferencePoint(std::size_t k, double t)>;

// The trajectory and its analytic derivatives at t (a copy of `trajectory` travels with it).
Reference analytic_reference(const MultiSineTrajectory& trajectory);

// Where a run starts: the pendulum at rest (the design notes' test), planar2 on its reference,
// which avoids an initial transient that neither the excitation nor the tracking test needs.
PlantState starting_state(SimulatedPlant which, const ReferencePoint& reference_at_zero);

// What the loop knows at step k, before the plant moves.
struct LoopStep {
  std::size_t k = 0;
  double t = 0.0;  // k dt
  ReferencePoint reference;
  PlantState state;
};

// The computed-torque law's commanded acceleration v = ddq_d + kd (dq_d - dq) + kp (q_d - q).
Eigen::VectorXd commanded_acceleration(const PdGains& gains, const LoopStep& step);

// The torque held over a step and the plant that receives it (a payload change swaps the plant).
struct AppliedTorque {
  const Plant& plant;
  Eigen::VectorXd tau;
};

// What a run adds to the loop.
class PlantRun {
 public:
  virtual ~PlantRun() = default;
  virtual AppliedTorque control(const LoopStep& step) = 0;
  // After the plant step; `next` is the state at t + dt.
  virtual void record(const LoopStep& step, const AppliedTorque& applied, const PlantState& next) = 0;
};

// Steps k = 0 .. steps - 1 from `start`, as the header comment says.
void run_plant_loop(const Reference& reference, std::size_t steps, double dt, PlantState start, PlantRun& run);

// A column's name for joint j (0-based), numbered from 1 as table.hpp's convention has it: "q_1",
// "q_2" (the plants have no joint names).
std::string joint_column(const char* quantity, int j);

}  // namespace gpcomp::sim::detail
