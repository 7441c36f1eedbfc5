// The body of fuzz_model_json and fuzz_model_cbor: a model file's bytes through model_from_bytes,
// with the checksum comparison off (gpcomp::runtime::ModelLoadOptions) so that edited files reach every
// check behind it. A model that loads must be usable and must survive a round trip: a Predictor
// is built and predicts at z = 0, and the model is written and read back with its checksum.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "fuzz_support.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/predictor.hpp"

namespace gpcomp::fuzz {

inline int fuzz_model_file(const std::uint8_t* data, std::size_t size, runtime::ModelEncoding encoding) {
  runtime::ModelLoadOptions options;
  options.verify_checksum = false;
  std::shared_ptr<const runtime::Model> model;
  try {
    model = std::make_shared<const runtime::Model>(runtime::model_from_bytes(std::span(data, size), encoding, "fuzz", options));
  } catch (const Error&) {
    return 0;
  }
  try {
    runtime::Predictor predictor(model);
    const std::vector<double> x(static_cast<std::size_t>(model->input_dim()), 0.0);
    std::vector<double> mean(static_cast<std::size_t>(model->output_dim()));
    std::vector<double> variance(model->has_variance() ? mean.size() : 0);
    const runtime::PredictStatus status = predictor.predict(x, mean, variance);
    if (status != runtime::PredictStatus::ok) finding(std::string("predict: ") + runtime::predict_status_message(status));
    runtime::model_from_json(runtime::model_to_json(*model), "round trip");
  } catch (const Error& e) {
    finding(std::string("a model that loads is refused afterwards: ") + e.what());
  }
  return 0;
}

}  // namespace gpcomp::fuzz
