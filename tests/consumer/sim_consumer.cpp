// The installed simulation library: the pendulum's forward dynamics inverts its inverse dynamics,
// and the torque the nominal model misses is the closed form of pendulum.hpp.
#include <cmath>
#include <iostream>

#include <gpcomp/sim/pendulum.hpp>

int main() {
  const gpcomp::sim::PendulumModel plant = gpcomp::sim::true_pendulum(), nominal = gpcomp::sim::nominal_pendulum();
  const double q = 0.7, dq = 0.2, ddq = 1.5;
  const double tau = plant.inverse_dynamics(q, dq, ddq);
  const double back = plant.forward_dynamics(q, dq, tau);
  const double missed = gpcomp::sim::pendulum_unmodelled_torque(plant, nominal, q, dq, ddq);
  const double expected = tau - nominal.inverse_dynamics(q, dq, ddq);
  std::cout << "ddq = " << back << " (expected " << ddq << "), missed torque = " << missed << " (expected " << expected << ")\n";
  return std::abs(back - ddq) < 1e-12 && std::abs(missed - expected) < 1e-12 ? 0 : 1;
}
