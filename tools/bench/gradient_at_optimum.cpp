// The analytic LML gradient of a fitted exact model against central differences, at the model's
// own hyperparameters: is a stop of the optimiser a stationary point, and is the LML smooth
// enough there for a line search (issue 12's optimiser study)?
//   gradient_at_optimum MODEL.json DATA.csv   (the data gp-fit was given; first output only)
#include <cstdio>
#include <exception>

#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/standardization.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s MODEL DATA.csv\n", argv[0]);
    return 2;
  }
  try {
    using namespace gpcomp::train;
    const auto model = gpcomp::runtime::load_model(argv[1]);
    if (model->sparse()) throw std::runtime_error("an exact model is needed");
    const gpcomp::runtime::OutputModel& out = model->outputs[0];
    const Dataset data = load_dataset(argv[2], model->input_names, {out.name});
    const Eigen::MatrixXd z = standardize(data.inputs, fit_standardization(data.inputs));
    const Eigen::VectorXd y = standardize(data.outputs.col(0), fit_standardization(data.outputs.col(0))).col(0);
    ExactGp gp(out.kernel, z, y);
    const Eigen::VectorXd theta = out.log_parameters;
    const LmlEvaluation at = gp.log_marginal_likelihood(theta, true);
    std::printf("%s: LML %.10f (stored %.10f), jitter %g\n", out.name.c_str(), at.value, out.log_marginal_likelihood, at.jitter);
    std::printf("%-24s %10s %14s %14s %14s\n", "parameter", "log value", "analytic", "fd h=1e-4", "fd h=1e-6");
    const auto names = gpcomp::runtime::gp_parameter_names(out.kernel);
    for (Eigen::Index i = 0; i < theta.size(); ++i) {
      double fd[2];
      for (int k = 0; k < 2; ++k) {
        const double h = k == 0 ? 1e-4 : 1e-6;
        Eigen::VectorXd up = theta, down = theta;
        up[i] += h;
        down[i] -= h;
        fd[k] = (gp.log_marginal_likelihood(up, false).value - gp.log_marginal_likelihood(down, false).value) / (2 * h);
      }
      std::printf("%-24s %+10.4f %+14.6e %+14.6e %+14.6e\n", names[static_cast<std::size_t>(i)].c_str(), theta[i], at.gradient[i],
                  fd[0], fd[1]);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gradient_at_optimum: %s\n", e.what());
    return 1;
  }
  return 0;
}
