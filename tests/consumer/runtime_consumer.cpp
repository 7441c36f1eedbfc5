// Loads a model with the installed runtime library and predicts: argv[1] = model path. Under the
// runtime's namespace, gpcomp::runtime, and once more under the names from before the move
// (gpcomp::Predictor, ...), which an installed consumer still gets unless it defines
// GPCOMP_NO_DEPRECATED_NAMES.
#include <cmath>
#include <iostream>
#include <type_traits>

#include <gpcomp/runtime/model_io.hpp>
#include <gpcomp/runtime/predictor.hpp>

static_assert(std::is_same_v<gpcomp::Predictor, gpcomp::runtime::Predictor>);

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  gpcomp::runtime::Predictor predictor(gpcomp::runtime::load_model(argv[1]));
  const double x = 1.5;
  double mean = 0.0, variance = 0.0;
  if (predictor.predict(&x, &mean, &variance) != gpcomp::runtime::PredictStatus::ok) return 1;
  std::cout << "sin(1.5) ~ " << mean << " +- " << std::sqrt(variance) << '\n';
  gpcomp::Predictor old_name(gpcomp::load_model(argv[1]));  // the earlier names
  double old_mean = 0.0;
  if (old_name.predict(&x, &old_mean) != gpcomp::PredictStatus::ok || old_mean != mean) return 1;
  return std::abs(mean - std::sin(1.5)) < 1e-2 ? 0 : 1;
}
