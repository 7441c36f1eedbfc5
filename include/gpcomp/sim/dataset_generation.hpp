// Residual-dynamics data sets from a computed-torque controller tracking an excitation.
//
// At each sample k (t_k = k dt, state q_k, dq_k):
//
//   v_k     = ddq_des_k + kd (dq_des_k - dq_k) + kp (q_des_k - q_k)      commanded acceleration
//   tau_k   = nominal.inverse_dynamics(q_k, dq_k, v_k)                    computed torque
//   ddq_k   = plant.forward_dynamics(q_k, dq_k, tau_k)                    realised acceleration
//   dq_k+1  = dq_k + ddq_k dt,   q_k+1 = q_k + dq_k+1 dt                  semi-implicit Euler
//
// (the pendulum takes that one step per sample, as in the textbook; planar2 holds tau_k over dt
// and takes semi-implicit Euler substeps of at most 0.5 ms, see integrate_planar2, because its
// smooth Coulomb friction is too stiff for one 5 ms step)
//
// and the row recorded for sample k depends on the labelling recipe:
//
//   consistent  inputs (q_k, dq_k, ddq_k),         label tau_k - nominal.inverse_dynamics(q_k, dq_k, ddq_k)
//   notes       inputs (q_k+1, dq_k+1, ddq_des_k), label tau_k - nominal.inverse_dynamics(q_k+1, dq_k+1, ddq_k)
//
// The consistent label is exactly the torque the nominal model misses at its inputs; the notes
// recipe (a textbook example's) mixes the states of two times and records the desired instead of
// the realised acceleration. Optional Gaussian noise (GaussianNoise seeded by `seed`) is added to
// the labels only.
//
//   pendulum  q_des = 0.5 sin(2 t); dq_des, ddq_des by np.gradient (twice); kp = 50, kd = 10;
//             starts at q_0 = dq_0 = 0; columns t,q_1,dq_1,ddq_1,residual_1 (notes: ddq_des_1
//             instead of ddq_1)
//   planar2   q_des = planar2_excitation(), derivatives analytic; kp = 100, kd = 20 per joint;
//             one row every `record_every` control steps (4 by default: 40 s of excitation in 2000
//             rows covers far more of the 6-D input space than 10 s at every step would);
//             starts on the reference, q_0 = q_des(0), dq_0 = dq_des(0);
//             columns t,q_1,q_2,dq_1,dq_2,ddq_1,ddq_2,residual_1,residual_2 (notes: ddq_des_1,
//             ddq_des_2)
// Column names follow table.hpp's convention, joints numbered from 1 (the plants have no joint
// names).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/sim/trajectory.hpp"
#include "gpcomp/table/table.hpp"

namespace gpcomp::sim {

enum class SimulatedPlant { pendulum, planar2 };

// A nominal inverse dynamics tau = f(q, dq, ddq) (n entries each) that replaces the plant's
// analytic nominal model, e.g. a URDF chain from gpcomp_dynamics (gp-sim --urdf). Empty: the
// analytic nominal_pendulum() / nominal_planar2().
using InverseDynamics =
    std::function<Eigen::VectorXd(const Eigen::VectorXd& q, const Eigen::VectorXd& dq, const Eigen::VectorXd& ddq)>;
enum class LabelRecipe { consistent, notes };

// Names as written on the gp-sim command line ("pendulum", "notes", ...).
const char* plant_name(SimulatedPlant plant) noexcept;
const char* recipe_name(LabelRecipe recipe) noexcept;

// Proportional and derivative gains of the computed-torque law (the same for every joint).
struct PdGains {
  double kp = 0.0;
  double kd = 0.0;
};
inline constexpr PdGains pendulum_gains{.kp = 50.0, .kd = 10.0};
inline constexpr PdGains planar2_gains{.kp = 100.0, .kd = 20.0};

// q_des(t) = 0.5 sin(2 t).
MultiSine pendulum_excitation();
// The planar2 training excitation, four sines per joint around q = (0.3, 0.6) rad:
//   q1 = 0.3 + 0.40 sin(0.7 t) + 0.25 sin(1.9 t + 1.1) + 0.15 sin(3.7 t + 2.3) + 0.10 sin(5.3 t + 0.4)
//   q2 = 0.6 + 0.35 sin(1.1 t + 0.5) + 0.30 sin(2.3 t + 1.7) + 0.15 sin(4.1 t + 0.9) + 0.10 sin(6.1 t + 2.9)
MultiSineTrajectory planar2_excitation();

struct GenerationOptions {
  SimulatedPlant plant = SimulatedPlant::pendulum;
  LabelRecipe recipe = LabelRecipe::consistent;
  double duration = 5.0;  // [s]; samples t_k = k dt for k < sample_count(duration, dt)
  double dt = 0.01;       // [s]
  double noise = 0.0;     // standard deviation of the noise added to the labels [N m]
  int record_every = 1;   // keep one sample in this many (the controller still runs every dt)
  std::uint64_t seed = 1;
  // Raw robot log instead of a residual data set: columns t, q_*, tau_* (the torque applied, plus
  // `noise` as torque-sensor noise), nothing else; `position_noise` adds encoder noise to q*.
  // The recipe must be consistent. Each row draws the torque noise joint by joint, then the
  // position noise, from the one generator.
  bool raw_log = false;
  double position_noise = 0.0;  // [rad], raw_log only
  // The controller's nominal model (empty: the analytic one).
  InverseDynamics nominal;
};

// gp-sim's defaults: pendulum 5 s at dt = 0.01, every sample; planar2 40 s at dt = 0.005, every
// 4th sample (2000 rows; see datasets/README.md for why); no noise; seed 1.
GenerationOptions default_generation_options(SimulatedPlant plant);

// Simulates and labels (see the header comment): one row per recorded sample. Throws
// gpcomp::Error (usage) for a non-positive or non-finite duration or dt, too few or too many
// samples, or a negative or non-finite noise.
table::Table generate_dataset(const GenerationOptions& options);

}  // namespace gpcomp::sim
