#include "gpcomp/sim/dataset_generation.hpp"

#include <charconv>
#include <cmath>
#include <cstddef>
#include <system_error>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/sim/pendulum.hpp"
#include "gpcomp/sim/planar2.hpp"

namespace gpcomp::sim {
namespace {

void append_number(std::string& out, double value) {
  // 32 characters hold any double's shortest form ("-2.2250738585072014e-308" is 24).
  char buffer[32];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  if (error != std::errc()) throw Error(ErrorCode::io, "cannot format a number");
  out.append(buffer, end);
}

void check_noise(double noise) {
  if (!std::isfinite(noise) || noise < 0.0) {
    std::string message = "noise must be a non-negative standard deviation, got ";
    append_number(message, noise);
    throw Error(ErrorCode::usage, message);
  }
}

// The nominal inverse dynamics: the override when there is one, else the analytic model.
double pendulum_nominal_id(const GenerationOptions& options, const PendulumModel& nominal, double q, double dq, double a) {
  if (!options.nominal) return nominal.inverse_dynamics(q, dq, a);
  return options.nominal(Eigen::VectorXd::Constant(1, q), Eigen::VectorXd::Constant(1, dq), Eigen::VectorXd::Constant(1, a))[0];
}

Eigen::Vector2d planar2_nominal_id(const GenerationOptions& options, const Planar2Model& nominal, const Eigen::Vector2d& q,
                                   const Eigen::Vector2d& dq, const Eigen::Vector2d& a) {
  if (!options.nominal) return nominal.inverse_dynamics(q, dq, a);
  // Element by element: GCC 12 warns falsely (-Warray-bounds) on Vector2d -> VectorXd copies.
  Eigen::VectorXd q_(2), dq_(2), a_(2);
  q_ << q[0], q[1];
  dq_ << dq[0], dq[1];
  a_ << a[0], a[1];
  const Eigen::VectorXd tau = options.nominal(q_, dq_, a_);
  return Eigen::Vector2d(tau[0], tau[1]);
}

DataTable generate_pendulum(const GenerationOptions& options) {
  const std::size_t n = sample_count(options.duration, options.dt);
  const double dt = options.dt;
  const PendulumModel plant = true_pendulum();
  const PendulumModel nominal = nominal_pendulum();
  const PdGains gains = pendulum_gains;
  const MultiSine excitation = pendulum_excitation();

  Eigen::VectorXd q_des(static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) q_des[static_cast<Eigen::Index>(k)] = excitation.position(static_cast<double>(k) * dt);
  const Eigen::VectorXd dq_des = gradient(q_des, dt);
  const Eigen::VectorXd ddq_des = gradient(dq_des, dt);

  const bool notes = options.recipe == LabelRecipe::notes;
  const bool raw = options.raw_log;
  DataTable table;
  if (raw) {
    table.column_names = {"t", "q", "tau"};
  } else {
    table.column_names = {"t", "q", "dq", notes ? "ddq_des" : "ddq", "residual"};
  }
  table.values.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(table.column_names.size()));
  GaussianNoise noise(options.seed);

  double q = 0.0;
  double dq = 0.0;
  for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(n); ++k) {
    const double v = ddq_des[k] + gains.kd * (dq_des[k] - dq) + gains.kp * (q_des[k] - q);
    const double tau = pendulum_nominal_id(options, nominal, q, dq, v);
    const double ddq = plant.forward_dynamics(q, dq, tau);
    if (raw) {
      table.values.row(k) << static_cast<double>(k) * dt, q, tau;
      if (options.noise > 0.0) table.values(k, 2) += options.noise * noise();
      if (options.position_noise > 0.0) table.values(k, 1) += options.position_noise * noise();
      dq += ddq * dt;
      q += dq * dt;
      continue;
    }
    if (notes) {
      dq += ddq * dt;
      q += dq * dt;
      table.values.row(k) << static_cast<double>(k) * dt, q, dq, ddq_des[k], tau - pendulum_nominal_id(options, nominal, q, dq, ddq);
    } else {
      table.values.row(k) << static_cast<double>(k) * dt, q, dq, ddq, tau - pendulum_nominal_id(options, nominal, q, dq, ddq);
      dq += ddq * dt;
      q += dq * dt;
    }
    if (options.noise > 0.0) table.values(k, 4) += options.noise * noise();
  }
  return table;
}

DataTable generate_planar2(const GenerationOptions& options) {
  const std::size_t n = sample_count(options.duration, options.dt);
  const double dt = options.dt;
  const Planar2Model plant = true_planar2();
  const Planar2Model nominal = nominal_planar2();
  const PdGains gains = planar2_gains;
  const MultiSineTrajectory excitation = planar2_excitation();

  const bool notes = options.recipe == LabelRecipe::notes;
  const bool raw = options.raw_log;
  DataTable table;
  if (raw) {
    table.column_names = {"t", "q1", "q2", "tau1", "tau2"};
  } else if (notes) {
    table.column_names = {"t", "q1", "q2", "dq1", "dq2", "ddq_des1", "ddq_des2", "residual1", "residual2"};
  } else {
    table.column_names = {"t", "q1", "q2", "dq1", "dq2", "ddq1", "ddq2", "residual1", "residual2"};
  }
  const std::size_t every = static_cast<std::size_t>(options.record_every);
  table.values.resize(static_cast<Eigen::Index>((n + every - 1) / every), static_cast<Eigen::Index>(table.column_names.size()));
  GaussianNoise noise(options.seed);

  // Starting on the reference avoids an initial transient that the excitation does not need.
  Eigen::Vector2d q = excitation.position(0.0);
  Eigen::Vector2d dq = excitation.velocity(0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    const bool record = k % every == 0;
    const auto row = static_cast<Eigen::Index>(k / every);
    const Eigen::Vector2d q_des = excitation.position(t);
    const Eigen::Vector2d dq_des = excitation.velocity(t);
    const Eigen::Vector2d ddq_des = excitation.acceleration(t);
    const Eigen::Vector2d v = ddq_des + gains.kd * (dq_des - dq) + gains.kp * (q_des - q);
    const Eigen::Vector2d tau = planar2_nominal_id(options, nominal, q, dq, v);
    const Eigen::Vector2d ddq = plant.forward_dynamics(q, dq, tau);
    if (raw) {
      if (record) {
        table.values.row(row) << t, q.transpose(), tau.transpose();
        if (options.noise > 0.0) {
          table.values(row, 3) += options.noise * noise();
          table.values(row, 4) += options.noise * noise();
        }
        if (options.position_noise > 0.0) {
          table.values(row, 1) += options.position_noise * noise();
          table.values(row, 2) += options.position_noise * noise();
        }
      }
      integrate_planar2(plant, tau, dt, q, dq);
      continue;
    }
    if (notes) {
      integrate_planar2(plant, tau, dt, q, dq);
      const Eigen::Vector2d residual = tau - planar2_nominal_id(options, nominal, q, dq, ddq);
      if (record) table.values.row(row) << t, q.transpose(), dq.transpose(), ddq_des.transpose(), residual.transpose();
    } else {
      const Eigen::Vector2d residual = tau - planar2_nominal_id(options, nominal, q, dq, ddq);
      if (record) table.values.row(row) << t, q.transpose(), dq.transpose(), ddq.transpose(), residual.transpose();
      integrate_planar2(plant, tau, dt, q, dq);
    }
    if (record && options.noise > 0.0) {
      table.values(row, 7) += options.noise * noise();
      table.values(row, 8) += options.noise * noise();
    }
  }
  return table;
}

}  // namespace

const char* plant_name(SimulatedPlant plant) noexcept {
  switch (plant) {
    case SimulatedPlant::pendulum: return "pendulum";
    case SimulatedPlant::planar2: return "planar2";
  }
  return "unknown";
}

const char* recipe_name(LabelRecipe recipe) noexcept {
  switch (recipe) {
    case LabelRecipe::consistent: return "consistent";
    case LabelRecipe::notes: return "notes";
  }
  return "unknown";
}

MultiSine pendulum_excitation() {
  MultiSine q;
  q.offset = 0.0;
  q.amplitudes = Eigen::VectorXd::Constant(1, 0.5);
  q.frequencies = Eigen::VectorXd::Constant(1, 2.0);
  q.phases = Eigen::VectorXd::Zero(1);
  return q;
}

MultiSineTrajectory planar2_excitation() {
  // Incommensurate frequencies between 0.7 and 6.1 rad/s spread the samples over the workspace;
  // the amplitudes add up to 0.9 rad, so each joint stays within 0.9 rad of its offset.
  MultiSine q1;
  q1.offset = 0.3;
  q1.amplitudes = (Eigen::VectorXd(4) << 0.40, 0.25, 0.15, 0.10).finished();
  q1.frequencies = (Eigen::VectorXd(4) << 0.7, 1.9, 3.7, 5.3).finished();
  q1.phases = (Eigen::VectorXd(4) << 0.0, 1.1, 2.3, 0.4).finished();
  MultiSine q2;
  q2.offset = 0.6;
  q2.amplitudes = (Eigen::VectorXd(4) << 0.35, 0.30, 0.15, 0.10).finished();
  q2.frequencies = (Eigen::VectorXd(4) << 1.1, 2.3, 4.1, 6.1).finished();
  q2.phases = (Eigen::VectorXd(4) << 0.5, 1.7, 0.9, 2.9).finished();
  return MultiSineTrajectory{.joints = {q1, q2}};
}

GenerationOptions default_generation_options(SimulatedPlant plant) {
  GenerationOptions options;
  options.plant = plant;
  if (plant == SimulatedPlant::planar2) {
    options.duration = 40.0;
    options.dt = 0.005;
    options.record_every = 4;
  }
  return options;
}

DataTable generate_dataset(const GenerationOptions& options) {
  check_noise(options.noise);
  check_noise(options.position_noise);
  if (options.position_noise > 0.0 && !options.raw_log) throw Error(ErrorCode::usage, "--position-noise applies to raw logs only");
  if (options.raw_log && options.recipe != LabelRecipe::consistent) {
    throw Error(ErrorCode::usage, "a raw log has no labels: --raw-log takes no --recipe notes");
  }
  if (options.record_every < 1) throw Error(ErrorCode::usage, "record_every must be at least 1");
  if (options.plant == SimulatedPlant::pendulum && options.record_every != 1) {
    throw Error(ErrorCode::usage, "--record-every applies to planar2 only");
  }
  switch (options.plant) {
    case SimulatedPlant::pendulum: return generate_pendulum(options);
    case SimulatedPlant::planar2: return generate_planar2(options);
  }
  throw Error(ErrorCode::usage, "unknown plant");
}

std::string generation_command(const GenerationOptions& options) {
  std::string command = "gp-sim generate ";
  command += plant_name(options.plant);
  command += " --recipe ";
  command += recipe_name(options.recipe);
  command += " --duration ";
  append_number(command, options.duration);
  command += " --dt ";
  append_number(command, options.dt);
  command += " --noise ";
  append_number(command, options.noise);
  command += " --seed ";
  command += std::to_string(options.seed);
  if (options.record_every != 1) {
    command += " --record-every ";
    command += std::to_string(options.record_every);
  }
  if (options.raw_log) {
    command += " --raw-log --position-noise ";
    append_number(command, options.position_noise);
  }
  return command;
}

std::string format_csv(const DataTable& table, std::string_view comment) {
  std::string out;
  // About 20 characters a number.
  out.reserve(static_cast<std::size_t>(table.values.size()) * 21 + 256);
  if (!comment.empty()) {
    out += "# ";
    out += comment;
    out += '\n';
  }
  for (std::size_t j = 0; j < table.column_names.size(); ++j) {
    if (j > 0) out += ',';
    out += table.column_names[j];
  }
  out += '\n';
  for (Eigen::Index i = 0; i < table.values.rows(); ++i) {
    for (Eigen::Index j = 0; j < table.values.cols(); ++j) {
      if (j > 0) out += ',';
      append_number(out, table.values(i, j));
    }
    out += '\n';
  }
  return out;
}

std::string generate_csv(const GenerationOptions& options) {
  return format_csv(generate_dataset(options), generation_command(options));
}

}  // namespace gpcomp::sim
