// The C API (c_api.h) over load_model and Predictor. Every entry point is noexcept: load catches
// everything and reports through the thread-local last-error text; the others cannot throw.
#include "gpcomp/runtime/c_api.h"

#include <exception>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/predictor.hpp"

static_assert(GPCOMP_OK == static_cast<int>(gpcomp::PredictStatus::ok));
static_assert(GPCOMP_WRONG_INPUT_DIMENSION == static_cast<int>(gpcomp::PredictStatus::wrong_input_dimension));
static_assert(GPCOMP_WRONG_OUTPUT_DIMENSION == static_cast<int>(gpcomp::PredictStatus::wrong_output_dimension));
static_assert(GPCOMP_NON_FINITE_INPUT == static_cast<int>(gpcomp::PredictStatus::non_finite_input));
static_assert(GPCOMP_NO_VARIANCE == static_cast<int>(gpcomp::PredictStatus::no_variance));

struct gpcomp_model {
  explicit gpcomp_model(std::shared_ptr<const gpcomp::Model> m) : model(m), predictor(std::move(m)) {}
  std::shared_ptr<const gpcomp::Model> model;
  gpcomp::Predictor predictor;
};

namespace {

thread_local std::string last_error;

void set_last_error(const char* text) noexcept {
  try {
    last_error = text;
  } catch (...) {
    last_error.clear();  // out of memory while reporting: leave it empty rather than throw
  }
}

const char* name_at(const std::vector<std::string>& names, int i) noexcept {
  if (i < 0 || static_cast<std::size_t>(i) >= names.size()) return nullptr;
  return names[static_cast<std::size_t>(i)].c_str();
}

}  // namespace

extern "C" {

gpcomp_model* gpcomp_model_load(const char* path) noexcept {
  if (path == nullptr) {
    set_last_error("gpcomp_model_load: path is NULL");
    return nullptr;
  }
  try {
    auto* handle = new gpcomp_model(gpcomp::load_model(path));
    set_last_error("");
    return handle;
  } catch (const std::bad_alloc&) {
    set_last_error("gpcomp_model_load: out of memory");
  } catch (const std::exception& e) {
    set_last_error(e.what());
  } catch (...) {
    set_last_error("gpcomp_model_load: unknown error");
  }
  return nullptr;
}

void gpcomp_model_free(gpcomp_model* model) noexcept { delete model; }

const char* gpcomp_last_error(void) noexcept { return last_error.c_str(); }

const char* gpcomp_status_message(int status) noexcept {
  if (status == GPCOMP_INVALID_HANDLE) return "model handle is NULL";
  if (status < GPCOMP_OK || status > GPCOMP_NO_VARIANCE) return "unknown status";
  return gpcomp::predict_status_message(static_cast<gpcomp::PredictStatus>(status));
}

int gpcomp_input_dim(const gpcomp_model* model) noexcept {
  return model ? static_cast<int>(model->predictor.input_dim()) : -1;
}

int gpcomp_output_dim(const gpcomp_model* model) noexcept {
  return model ? static_cast<int>(model->predictor.output_dim()) : -1;
}

const char* gpcomp_input_name(const gpcomp_model* model, int i) noexcept {
  return model ? name_at(model->model->input_names, i) : nullptr;
}

const char* gpcomp_output_name(const gpcomp_model* model, int i) noexcept {
  if (model == nullptr || i < 0 || static_cast<std::size_t>(i) >= model->model->outputs.size()) return nullptr;
  return model->model->outputs[static_cast<std::size_t>(i)].name.c_str();
}

int gpcomp_has_variance(const gpcomp_model* model) noexcept { return model && model->model->has_variance() ? 1 : 0; }

int gpcomp_predict(gpcomp_model* model, const double* x, double* mean, double* variance) noexcept {
  if (model == nullptr) return GPCOMP_INVALID_HANDLE;
  return static_cast<int>(model->predictor.predict(x, mean, variance));
}

}  // extern "C"
