// The C API (c_api.h) over load_model and Predictor. Every entry point is noexcept: load catches
// everything and reports through the thread-local last-error text; the others cannot throw.
#include "gpcomp/runtime/c_api.h"

#include <atomic>
#include <cmath>
#include <exception>
#include <memory>
#include <new>
#include <span>
#include <string>
#include <vector>

#include "gpcomp/runtime/error_bound.hpp"
#include "gpcomp/runtime/local_gp.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/online_exchange.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/runtime/predictor.hpp"

static_assert(GPCOMP_OK == static_cast<int>(gpcomp::runtime::PredictStatus::ok));
static_assert(GPCOMP_WRONG_INPUT_DIMENSION == static_cast<int>(gpcomp::runtime::PredictStatus::wrong_input_dimension));
static_assert(GPCOMP_WRONG_OUTPUT_DIMENSION == static_cast<int>(gpcomp::runtime::PredictStatus::wrong_output_dimension));
static_assert(GPCOMP_NON_FINITE_INPUT == static_cast<int>(gpcomp::runtime::PredictStatus::non_finite_input));
static_assert(GPCOMP_NO_VARIANCE == static_cast<int>(gpcomp::runtime::PredictStatus::no_variance));
static_assert(GPCOMP_OUT_OF_MEMORY == static_cast<int>(gpcomp::runtime::PredictStatus::out_of_memory));

struct gpcomp_model {
  explicit gpcomp_model(std::shared_ptr<const gpcomp::runtime::Model> m) : model(m), predictor(std::move(m)) {}
  std::shared_ptr<const gpcomp::runtime::Model> model;
  gpcomp::runtime::Predictor predictor;
};

static_assert(GPCOMP_ADDED == static_cast<int>(gpcomp::runtime::AddResult::added));
static_assert(GPCOMP_SKIPPED == static_cast<int>(gpcomp::runtime::AddResult::skipped));
static_assert(GPCOMP_REJECTED == static_cast<int>(gpcomp::runtime::AddResult::rejected));
static_assert(GPCOMP_BAD_INPUT == static_cast<int>(gpcomp::runtime::AddResult::bad_input));

struct gpcomp_online {
  gpcomp_online(gpcomp::runtime::OnlineOptions o, std::shared_ptr<const gpcomp::runtime::Model> m)
      : options(o), first_model(m), exchange(std::make_unique<gpcomp::runtime::OnlineGp>(std::move(m), o)) {}
  gpcomp::runtime::OnlineOptions options;
  std::shared_ptr<const gpcomp::runtime::Model> first_model;  // what a retrained model must match
  gpcomp::runtime::OnlineExchange exchange;
  std::atomic<bool> retrain_requested{false};
};

struct gpcomp_local {
  gpcomp_local(gpcomp::runtime::LocalOptions o, std::shared_ptr<const gpcomp::runtime::Model> m)
      : options(o), first_model(m), exchange(std::make_unique<gpcomp::runtime::LocalGp>(std::move(m), o)) {}
  gpcomp::runtime::LocalOptions options;
  std::shared_ptr<const gpcomp::runtime::Model> first_model;
  gpcomp::runtime::LocalExchange exchange;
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

// "function: text".
void set_last_error(const char* function, const char* text) noexcept {
  try {
    last_error = function;
    last_error += text;
  } catch (...) {
    last_error.clear();
  }
}

const char* name_at(const std::vector<std::string>& names, int i) noexcept {
  if (i < 0 || static_cast<std::size_t>(i) >= names.size()) return nullptr;
  return names[static_cast<std::size_t>(i)].c_str();
}

// The handle of an online model (gpcomp_online, gpcomp_local) from options already checked, or
// NULL with the reason in the last-error text.
template <class Handle, class Options>
Handle* create_handle(const Options& options, const gpcomp_model* model, const char* function) noexcept {
  try {
    auto* handle = new Handle(options, model->model);
    set_last_error("");
    return handle;
  } catch (const std::bad_alloc&) {
    set_last_error(function, ": out of memory");
  } catch (const std::exception& e) {
    set_last_error(e.what());
  } catch (...) {
    set_last_error(function, ": unknown error");
  }
  return nullptr;
}

// Builds a Learner from `retrained` with the handle's options and publishes it: 1, 0 while the
// last one waits, -1 on failure.
template <class Learner, class Handle>
int publish_to(Handle* handle, const gpcomp_model* retrained, const char* function) noexcept {
  if (handle == nullptr || retrained == nullptr) {
    set_last_error(function, ": handle or model is NULL");
    return -1;
  }
  try {
    if (handle->exchange.waiting()) return 0;
    const gpcomp::runtime::Model& current = *handle->first_model;  // not the loop's model: that one is the loop's
    if (retrained->model->input_names != current.input_names || retrained->model->output_dim() != current.output_dim()) {
      set_last_error(function, ": the retrained model's inputs or outputs differ from the online model's");
      return -1;
    }
    auto fresh = std::make_unique<Learner>(retrained->model, handle->options);
    return handle->exchange.publish(fresh) ? 1 : 0;
  } catch (const std::bad_alloc&) {
    set_last_error(function, ": out of memory");
  } catch (const std::exception& e) {
    set_last_error(e.what());
  } catch (...) {
    set_last_error(function, ": unknown error");
  }
  return -1;
}

// The loop's calls on either online handle (gpcomp_online, gpcomp_local).
template <class Handle>
int add_through(Handle* handle, const double* x, const double* y) noexcept {
  if (handle == nullptr) return GPCOMP_INVALID_HANDLE;
  return static_cast<int>(handle->exchange.online().add(x, y));
}

template <class Handle>
int predict_through(Handle* handle, const double* x, double* mean, double* variance) noexcept {
  if (handle == nullptr) return GPCOMP_INVALID_HANDLE;
  return static_cast<int>(handle->exchange.online().predict(x, mean, variance));
}

template <class Handle>
long long size_of(const Handle* handle) noexcept {
  return handle ? static_cast<long long>(handle->exchange.online().size()) : -1;
}

template <class Handle>
int accept_on(Handle* handle) noexcept {
  if (handle == nullptr) return GPCOMP_INVALID_HANDLE;
  return handle->exchange.accept() ? 1 : 0;
}

bool valid_trigger(int trigger, const char* function) noexcept {
  if (trigger >= GPCOMP_TRIGGER_ALWAYS && trigger <= GPCOMP_TRIGGER_ERROR_OR_VARIANCE) return true;
  set_last_error(function, ": trigger must be one of GPCOMP_TRIGGER_*");
  return false;
}

gpcomp::runtime::AddTrigger trigger_of(int trigger, double kappa, double variance_ratio) noexcept {
  gpcomp::runtime::AddTrigger t;
  t.kind = static_cast<gpcomp::runtime::AddTrigger::Kind>(trigger);
  t.kappa = kappa;
  t.variance_ratio = variance_ratio;
  return t;
}

}  // namespace

extern "C" {

gpcomp_model* gpcomp_model_load(const char* path) noexcept {
  if (path == nullptr) {
    set_last_error("gpcomp_model_load: path is NULL");
    return nullptr;
  }
  try {
    auto* handle = new gpcomp_model(gpcomp::runtime::load_model(path));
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
  if (status == GPCOMP_NO_ERROR_BOUND) return "the model stores no error bound, or the values are not finite";
  // PredictStatus has int as its underlying type, so any int converts; the message function
  // gives "unknown status" for a value that is none of its enumerators.
  return gpcomp::runtime::predict_status_message(static_cast<gpcomp::runtime::PredictStatus>(status));
}

int gpcomp_error_bound(const gpcomp_model* model, const double* mean, const double* variance, const double* weight,
                       double* delta) noexcept {
  if (model == nullptr || mean == nullptr || variance == nullptr || delta == nullptr) return GPCOMP_INVALID_HANDLE;
  const std::size_t m = model->predictor.output_dim();
  const double value = gpcomp::runtime::compensation_error_bound(*model->model, std::span<const double>(mean, m),
                                                        std::span<const double>(variance, m),
                                                        weight ? std::span<const double>(weight, m) : std::span<const double>());
  if (!std::isfinite(value)) return GPCOMP_NO_ERROR_BOUND;
  *delta = value;
  return GPCOMP_OK;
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

int gpcomp_predict_batch(gpcomp_model* model, const double* x, size_t rows, double* mean, double* variance,
                         int threads) noexcept {
  if (model == nullptr) return GPCOMP_INVALID_HANDLE;
  return static_cast<int>(model->predictor.predict_batch(x, static_cast<Eigen::Index>(rows), mean, variance, threads));
}

void gpcomp_online_default_options(gpcomp_online_options* options) noexcept {
  if (options == nullptr) return;
  const gpcomp::runtime::OnlineOptions defaults;
  options->capacity = static_cast<int>(defaults.capacity);
  options->forgetting = defaults.forgetting;
  options->trigger = static_cast<int>(defaults.trigger.kind);
  options->kappa = defaults.trigger.kappa;
  options->variance_ratio = defaults.trigger.variance_ratio;
  options->observation = defaults.variance == gpcomp::runtime::VarianceKind::observation ? 1 : 0;
}

gpcomp_online* gpcomp_online_create(const gpcomp_model* model, const gpcomp_online_options* options) noexcept {
  if (model == nullptr || options == nullptr) {
    set_last_error("gpcomp_online_create: model or options is NULL");
    return nullptr;
  }
  if (!valid_trigger(options->trigger, "gpcomp_online_create")) return nullptr;
  gpcomp::runtime::OnlineOptions o;
  o.capacity = options->capacity;
  o.forgetting = options->forgetting;
  o.trigger = trigger_of(options->trigger, options->kappa, options->variance_ratio);
  o.variance = options->observation ? gpcomp::runtime::VarianceKind::observation : gpcomp::runtime::VarianceKind::latent;
  return create_handle<gpcomp_online>(o, model, "gpcomp_online_create");
}

void gpcomp_online_free(gpcomp_online* online) noexcept { delete online; }

int gpcomp_online_add(gpcomp_online* online, const double* x, const double* y) noexcept { return add_through(online, x, y); }

int gpcomp_online_predict(gpcomp_online* online, const double* x, double* mean, double* variance) noexcept {
  return predict_through(online, x, mean, variance);
}

long long gpcomp_online_size(const gpcomp_online* online) noexcept { return size_of(online); }

long long gpcomp_online_count(const gpcomp_online* online, int result) noexcept {
  if (online == nullptr) return -1;
  const gpcomp::runtime::OnlineGp& o = online->exchange.online();
  switch (result) {
    case GPCOMP_ADDED: return static_cast<long long>(o.added());
    case GPCOMP_SKIPPED: return static_cast<long long>(o.skipped());
    case GPCOMP_REJECTED: return static_cast<long long>(o.rejected());
    case GPCOMP_BASIS_FAILURES: return static_cast<long long>(o.basis_failures());
    default: return -1;
  }
}

int gpcomp_online_publish(gpcomp_online* online, const gpcomp_model* retrained) noexcept {
  return publish_to<gpcomp::runtime::OnlineGp>(online, retrained, "gpcomp_online_publish");
}

int gpcomp_online_accept(gpcomp_online* online) noexcept { return accept_on(online); }

void gpcomp_online_request_retrain(gpcomp_online* online) noexcept {
  if (online != nullptr) online->retrain_requested.store(true, std::memory_order_relaxed);
}

int gpcomp_online_retrain_requested(gpcomp_online* online) noexcept {
  return online != nullptr && online->retrain_requested.exchange(false, std::memory_order_relaxed) ? 1 : 0;
}

void gpcomp_local_default_options(gpcomp_local_options* options) noexcept {
  if (options == nullptr) return;
  const gpcomp::runtime::LocalOptions defaults;
  options->expert_size = static_cast<long long>(defaults.expert_size);
  options->max_points = static_cast<long long>(defaults.max_points);
  options->max_experts = static_cast<long long>(defaults.max_experts);
  options->overlap = defaults.overlap;
  options->blend = static_cast<int>(defaults.blend);
  options->precision_weights = defaults.precision_weights ? 1 : 0;
  options->trigger = static_cast<int>(defaults.trigger.kind);
  options->kappa = defaults.trigger.kappa;
  options->variance_ratio = defaults.trigger.variance_ratio;
  options->observation = defaults.variance == gpcomp::runtime::VarianceKind::observation ? 1 : 0;
}

gpcomp_local* gpcomp_local_create(const gpcomp_model* model, const gpcomp_local_options* options) noexcept {
  if (model == nullptr || options == nullptr) {
    set_last_error("gpcomp_local_create: model or options is NULL");
    return nullptr;
  }
  if (!valid_trigger(options->trigger, "gpcomp_local_create")) return nullptr;
  gpcomp::runtime::LocalOptions o;
  o.expert_size = static_cast<Eigen::Index>(options->expert_size);
  o.max_points = static_cast<Eigen::Index>(options->max_points);
  o.max_experts = static_cast<Eigen::Index>(options->max_experts);
  o.overlap = options->overlap;
  o.blend = options->blend;
  o.precision_weights = options->precision_weights != 0;
  o.trigger = trigger_of(options->trigger, options->kappa, options->variance_ratio);
  o.variance = options->observation ? gpcomp::runtime::VarianceKind::observation : gpcomp::runtime::VarianceKind::latent;
  return create_handle<gpcomp_local>(o, model, "gpcomp_local_create");
}

void gpcomp_local_free(gpcomp_local* local) noexcept { delete local; }

int gpcomp_local_add(gpcomp_local* local, const double* x, const double* y) noexcept { return add_through(local, x, y); }

int gpcomp_local_predict(gpcomp_local* local, const double* x, double* mean, double* variance) noexcept {
  return predict_through(local, x, mean, variance);
}

long long gpcomp_local_size(const gpcomp_local* local) noexcept { return size_of(local); }

long long gpcomp_local_count(const gpcomp_local* local, int which) noexcept {
  if (local == nullptr) return -1;
  const gpcomp::runtime::LocalGp& l = local->exchange.online();
  switch (which) {
    case GPCOMP_ADDED: return static_cast<long long>(l.added());
    case GPCOMP_SKIPPED: return static_cast<long long>(l.skipped());
    case GPCOMP_REJECTED: return static_cast<long long>(l.rejected());
    case GPCOMP_DROPPED: return static_cast<long long>(l.dropped());
    case GPCOMP_SPLITS: return static_cast<long long>(l.splits());
    case GPCOMP_EXPERTS: return static_cast<long long>(l.experts());
    default: return -1;
  }
}

int gpcomp_local_publish(gpcomp_local* local, const gpcomp_model* retrained) noexcept {
  return publish_to<gpcomp::runtime::LocalGp>(local, retrained, "gpcomp_local_publish");
}

int gpcomp_local_accept(gpcomp_local* local) noexcept { return accept_on(local); }

}  // extern "C"
