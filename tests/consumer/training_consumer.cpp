// Fits a tiny model with the installed training library and saves it: argv[1] = model path.
#include <cmath>
#include <iostream>

#include <gpcomp/train/fit.hpp>
#include <gpcomp/runtime/model_io.hpp>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  Eigen::MatrixXd x(20, 1), y(20, 1);
  for (int i = 0; i < 20; ++i) {
    x(i, 0) = 0.3 * i;
    y(i, 0) = std::sin(x(i, 0));
  }
  gpcomp::train::FitOptions options;
  const gpcomp::train::FitResult fit = gpcomp::train::fit_gp(gpcomp::train::make_dataset(x, y, {"x"}, {"y"}), options);
  gpcomp::runtime::save_model(fit.model, argv[1]);
  std::cout << "fitted, LML " << fit.outputs[0].log_marginal_likelihood << '\n';
  return 0;
}
