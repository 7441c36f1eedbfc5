// Loads a model with the installed runtime library and predicts: argv[1] = model path.
#include <cmath>
#include <iostream>

#include <gpcomp/runtime/model_io.hpp>
#include <gpcomp/runtime/predictor.hpp>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  gpcomp::Predictor predictor(gpcomp::load_model(argv[1]));
  const double x = 1.5;
  double mean = 0.0, variance = 0.0;
  if (predictor.predict(&x, &mean, &variance) != gpcomp::PredictStatus::ok) return 1;
  std::cout << "sin(1.5) ~ " << mean << " +- " << std::sqrt(variance) << '\n';
  return std::abs(mean - std::sin(1.5)) < 1e-2 ? 0 : 1;
}
