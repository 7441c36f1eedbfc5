#include "chain_dataset.hpp"

#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/table.hpp"

namespace gpcomp::tools {
namespace {

double link_length(int i) { return 0.4 - 0.03 * i; }  // i = 0 .. links-1
double link_mass(int i) { return 3.0 - 0.3 * i; }

std::string inertial(double mass, double com_x, double length) {
  std::ostringstream out;
  out.precision(17);
  const double izz = mass * length * length / 12.0;
  out << "    <inertial><origin xyz=\"" << com_x << " 0 0\"/><mass value=\"" << mass << "\"/>"
      << "<inertia ixx=\"1e-3\" ixy=\"0\" ixz=\"0\" iyy=\"" << izz << "\" iyz=\"0\" izz=\"" << izz << "\"/></inertial>\n";
  return out.str();
}

// Unit-less uniform in [0, 1) from the top 53 bits (the same on every platform).
double unit_uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

std::string chain_urdf(int links, bool true_model) {
  std::ostringstream out;
  out.precision(17);
  out << "<?xml version=\"1.0\"?>\n<robot name=\"chain" << links << (true_model ? "_true" : "_nominal") << "\">\n"
      << "  <link name=\"base\"/>\n";
  for (int i = 0; i < links; ++i) {
    const double length = link_length(i);
    const double mass = true_model ? link_mass(i) * (1.0 + 0.15 * std::sin(i + 1.0)) : link_mass(i);
    const double com = true_model ? length * (0.5 + 0.05 * std::cos(i + 1.0)) : 0.5 * length;
    out << "  <link name=\"link" << i + 1 << "\">\n" << inertial(mass, com, length) << "  </link>\n";
    out << "  <joint name=\"joint" << i + 1 << "\" type=\"continuous\"><parent link=\""
        << (i == 0 ? std::string("base") : "link" + std::to_string(i)) << "\"/><child link=\"link" << i + 1 << "\"/>"
        << "<origin xyz=\"" << (i == 0 ? 0.0 : link_length(i - 1)) << " 0 0\"/><axis xyz=\"0 0 1\"/></joint>\n";
  }
  if (true_model) {
    out << "  <link name=\"payload\">\n" << inertial(0.8, 0.0, 0.05) << "  </link>\n"
        << "  <joint name=\"payload_mount\" type=\"fixed\"><parent link=\"link" << links
        << "\"/><child link=\"payload\"/><origin xyz=\"" << link_length(links - 1) << " 0 0\"/></joint>\n";
  }
  out << "</robot>\n";
  return out.str();
}

std::string chain_dataset_csv(const ChainDatasetOptions& o, const std::string& command) {
  if (o.links < 1 || o.links > 20) throw Error(ErrorCode::usage, "--links must be between 1 and 20");
  if (o.rows < 1) throw Error(ErrorCode::usage, "--rows must be at least 1");
  if (!(o.rate > 0.0) || !std::isfinite(o.rate)) throw Error(ErrorCode::usage, "--rate must be a positive number");
  if (!(o.ripple >= 0.0) || !std::isfinite(o.ripple)) throw Error(ErrorCode::usage, "--ripple must be a number >= 0");
  if (!(o.noise_correlation >= 0.0) || !std::isfinite(o.noise_correlation)) {
    throw Error(ErrorCode::usage, "--noise-correlation must be a number >= 0");
  }
  // The true torque is true_scale * truth(q, dq, ddq) + friction (see the header).
  std::unique_ptr<dynamics::UrdfChainModel> nominal, truth;
  double true_scale = 1.0;
  dynamics::UrdfChainOptions chain;
  if (o.urdf.empty()) {
    chain.gravity = Eigen::Vector3d(0.0, -9.81, 0.0);
    nominal = dynamics::UrdfChainModel::from_string(chain_urdf(o.links, false), chain, "chain nominal");
    chain.tip = "payload";
    truth = dynamics::UrdfChainModel::from_string(chain_urdf(o.links, true), chain, "chain true");
  } else {
    nominal = dynamics::UrdfChainModel::from_file(o.urdf, chain);
    const double tilt = 2.0 * std::numbers::pi / 180.0;
    chain.gravity = Eigen::Vector3d(0.0, 9.81 * std::sin(tilt), -9.81 * std::cos(tilt));
    truth = dynamics::UrdfChainModel::from_file(o.urdf, chain);
    true_scale = 1.08;
  }
  const int n = nominal->dof();
  std::mt19937_64 rng(o.seed);
  constexpr int kSines = 3;
  Eigen::MatrixXd amplitude(n, kSines), omega(n, kSines), phase(n, kSines);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < kSines; ++k) {
      amplitude(i, k) = (0.2 + 0.4 * unit_uniform(rng)) / (k + 1);
      omega(i, k) = 2.0 * std::numbers::pi * (0.05 + 0.45 * unit_uniform(rng));
      phase(i, k) = 2.0 * std::numbers::pi * unit_uniform(rng);
    }
  }
  std::normal_distribution<double> normal(0.0, 1.0);
  std::ostringstream out;
  out.precision(17);
  out << "# " << command << '\n';
  out << 't';
  for (const char* g : {"q", "dq", "ddq", "residual"}) {
    for (int i = 0; i < n; ++i) out << ',' << table::joint_column(g, i + 1);
  }
  out << '\n';
  // The noise's step-to-step correlation (0: white) and each joint's current value.
  const double a = o.noise_correlation > 0.0 ? std::exp(-1.0 / (o.rate * o.noise_correlation)) : 0.0;
  const double innovation = std::sqrt(1.0 - a * a);
  Eigen::VectorXd noise(n);
  Eigen::VectorXd q(n), dq(n), ddq(n), tau_true(n), tau_nominal(n);
  for (long r = 0; r < o.rows; ++r) {
    const double t = static_cast<double>(r) / o.rate;
    for (int i = 0; i < n; ++i) {
      q[i] = dq[i] = ddq[i] = 0.0;
      for (int k = 0; k < kSines; ++k) {
        const double a = amplitude(i, k), w = omega(i, k), angle = w * t + phase(i, k);
        q[i] += a * std::sin(angle);
        dq[i] += a * w * std::cos(angle);
        ddq[i] -= a * w * w * std::sin(angle);
      }
    }
    truth->inverse_dynamics(q, dq, ddq, tau_true);
    nominal->inverse_dynamics(q, dq, ddq, tau_nominal);
    out << t;
    for (const Eigen::VectorXd* v : {&q, &dq, &ddq}) {
      for (int i = 0; i < n; ++i) out << ',' << (*v)[i];
    }
    for (int i = 0; i < n; ++i) {
      const double friction = (0.3 / (i + 1)) * dq[i] + 0.2 * std::tanh(dq[i] / 0.02) + o.ripple * std::sin(3.0 * q[i]);
      const double w = normal(rng);
      noise[i] = r == 0 ? w : a * noise[i] + innovation * w;  // white (a = 0): noise[i] = w exactly
      out << ',' << true_scale * tau_true[i] + friction - tau_nominal[i] + o.noise * noise[i];
    }
    out << '\n';
  }
  return out.str();
}

}  // namespace gpcomp::tools
