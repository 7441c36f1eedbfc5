// The installed URDF nominal model: argv[1] = the pendulum URDF (tests/data/pendulum_nominal.urdf),
// whose inverse dynamics is m l^2 ddq + m g l sin(q) with m = 0.9 kg, l = 0.45 m.
#include <cmath>
#include <iostream>

#include <gpcomp/dynamics/nominal_model.hpp>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const auto model = gpcomp::dynamics::UrdfChainModel::from_file(argv[1]);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, 0.7), dq = Eigen::VectorXd::Constant(1, 0.2),
                        ddq = Eigen::VectorXd::Constant(1, 1.5);
  const double tau = model->inverse_dynamics(q, dq, ddq)[0];
  const double expected = 0.9 * 0.45 * 0.45 * 1.5 + 0.9 * 9.81 * 0.45 * std::sin(0.7);
  std::cout << "tau = " << tau << " (expected " << expected << ")\n";
  return std::abs(tau - expected) < 1e-9 ? 0 : 1;
}
