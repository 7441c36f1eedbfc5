#include "gpcomp/train/online_retraining.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <utility>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/dataset.hpp"

namespace gpcomp::train {
using runtime::Model;
using runtime::OnlineGp;
using runtime::OnlineOptions;
using runtime::OutputModel;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::VarianceKind;


namespace {

const RetrainingOptions& checked(const RetrainingOptions& options) {
  if (!(options.period > 0.0) || !std::isfinite(options.period)) {
    throw Error(ErrorCode::usage, "retraining: the period must be a positive number of seconds");
  }
  if (options.queue_capacity < 1 || options.max_rows < 1 || options.min_rows < 1 || options.drift_window < 1) {
    throw Error(ErrorCode::usage, "retraining: queue capacity, max rows, min rows and drift window must be at least 1");
  }
  if (options.fit.noise != FitOptions::Noise::white) {
    throw Error(ErrorCode::usage, "retraining: the refits have no times, so they take white noise (RetrainingOptions::fit.noise)");
  }
  if (fits_run_offset(options.fit)) {
    throw Error(ErrorCode::usage, "retraining: the refits have no runs, so they take no offset per run "
                                  "(RetrainingOptions::fit.rigid_body.torque_offset)");
  }
  if (options.max_rows > options.online.capacity) {
    throw Error(ErrorCode::usage, "retraining: max rows (" + std::to_string(options.max_rows) +
                                      ") exceeds the online window's capacity (" +
                                      std::to_string(options.online.capacity) + ")");
  }
  return options;
}

std::unique_ptr<OnlineGp> first_model(const std::shared_ptr<const Model>& initial, const OnlineOptions& options) {
  if (!initial) throw Error(ErrorCode::usage, "retraining: no initial model");
  return std::make_unique<OnlineGp>(initial, options);
}

}  // namespace

std::shared_ptr<const Model> refit_model(const Model& like, const Eigen::Ref<const Eigen::MatrixXd>& x,
                                         const Eigen::Ref<const Eigen::MatrixXd>& y, const FitOptions& options) {
  std::vector<std::string> outputs;
  for (const OutputModel& o : like.outputs) outputs.push_back(o.name);
  FitResult fit = fit_gp(make_dataset(x, y, like.input_names, outputs), options);
  return std::make_shared<const Model>(std::move(fit.model));
}

Retrainer::Retrainer(std::shared_ptr<const Model> initial, RetrainingOptions options)
    : options_(checked(options)), latest_(std::move(initial)), exchange_(first_model(latest_, options_.online)) {
  input_dim_ = latest_->input_dim();
  output_dim_ = latest_->output_dim();
  stride_ = input_dim_ + output_dim_;
  records_.assign(static_cast<std::size_t>(options_.queue_capacity * stride_), 0.0);
  held_x_.resize(options_.max_rows, input_dim_);
  held_y_.resize(options_.max_rows, output_dim_);
  drift_z2_.assign(static_cast<std::size_t>(options_.drift_window), 0.0);
  drift_predictor_ = std::make_unique<Predictor>(latest_, VarianceKind::observation);
  thread_ = std::thread([this] { run(); });
}

Retrainer::~Retrainer() {
  stop_.store(true, std::memory_order_relaxed);
  if (thread_.joinable()) thread_.join();
}

bool Retrainer::offer(const double* x, const double* y) noexcept {
  if (x == nullptr || y == nullptr) return false;
  for (Eigen::Index k = 0; k < input_dim_; ++k) {
    if (!std::isfinite(x[k])) return false;
  }
  for (Eigen::Index o = 0; o < output_dim_; ++o) {
    if (!std::isfinite(y[o])) return false;
  }
  const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  const std::uint64_t head = head_.load(std::memory_order_acquire);
  const auto capacity = static_cast<std::uint64_t>(options_.queue_capacity);
  if (tail - head >= capacity) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  double* record = records_.data() + static_cast<std::ptrdiff_t>((tail % capacity) * static_cast<std::uint64_t>(stride_));
  std::copy(x, x + input_dim_, record);
  std::copy(y, y + output_dim_, record + input_dim_);
  tail_.store(tail + 1, std::memory_order_release);
  return true;
}

std::string Retrainer::last_failure() const {
  const std::lock_guard<std::mutex> lock(failure_mutex_);
  return last_failure_;
}

void Retrainer::fail(const std::string& why) {
  {
    const std::lock_guard<std::mutex> lock(failure_mutex_);
    last_failure_ = why;
  }
  failed_.fetch_add(1, std::memory_order_relaxed);
}

void Retrainer::drain(OnlineGp* also_add_to) {
  const std::uint64_t tail = tail_.load(std::memory_order_acquire);
  std::uint64_t head = head_.load(std::memory_order_relaxed);
  const auto capacity = static_cast<std::uint64_t>(options_.queue_capacity);
  Eigen::VectorXd mean(output_dim_), variance(output_dim_);
  for (; head != tail; ++head) {
    const double* record = records_.data() + static_cast<std::ptrdiff_t>((head % capacity) * static_cast<std::uint64_t>(stride_));
    const Eigen::Map<const Eigen::VectorXd> x(record, input_dim_), y(record + input_dim_, output_dim_);
    held_x_.row(held_next_) = x.transpose();
    held_y_.row(held_next_) = y.transpose();
    held_next_ = (held_next_ + 1) % options_.max_rows;
    held_ = std::min(held_ + 1, options_.max_rows);
    if (options_.drift_threshold > 0.0 && drift_predictor_->predict(x.data(), mean.data(), variance.data()) == PredictStatus::ok) {
      double z2 = 0.0;
      for (Eigen::Index o = 0; o < output_dim_; ++o) z2 += (y[o] - mean[o]) * (y[o] - mean[o]) / std::max(variance[o], 1e-300);
      drift_z2_[drift_next_] = z2 / static_cast<double>(output_dim_);
      drift_next_ = (drift_next_ + 1) % drift_z2_.size();
      drift_count_ = std::min(drift_count_ + 1, drift_z2_.size());
    }
    if (also_add_to != nullptr) also_add_to->add(x.data(), y.data());
  }
  head_.store(head, std::memory_order_release);
}

bool Retrainer::refit() {
  drift_count_ = 0;  // the drift test starts over after every attempt, failed or not
  drift_next_ = 0;
  if (held_ < options_.min_rows) {
    fail("retraining: " + std::to_string(held_) + " points held, fewer than " + std::to_string(options_.min_rows));
    return false;
  }
  try {
    Eigen::MatrixXd x(held_, input_dim_), y(held_, output_dim_);
    const Eigen::Index start = (held_next_ - held_ + options_.max_rows) % options_.max_rows;  // oldest first
    for (Eigen::Index i = 0; i < held_; ++i) {
      x.row(i) = held_x_.row((start + i) % options_.max_rows);
      y.row(i) = held_y_.row((start + i) % options_.max_rows);
    }
    std::shared_ptr<const Model> model = refit_model(*latest_, x, y, options_.fit);
    auto fresh = std::make_unique<OnlineGp>(model, options_.online);
    drain(fresh.get());  // what arrived during the fit
    if (!exchange_.publish(fresh)) throw Error(ErrorCode::usage, "retraining: a published model still waits");
    latest_ = std::move(model);
    drift_predictor_ = std::make_unique<Predictor>(latest_, VarianceKind::observation);
    drift_count_ = 0;  // the samples drained during the fit were scored by the old model
    drift_next_ = 0;
    published_.fetch_add(1, std::memory_order_relaxed);
    return true;
  } catch (const std::exception& e) {
    fail(e.what());
    return false;
  }
}

void Retrainer::run() {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration<double>(options_.period);
  auto last = clock::now();
  while (!stop_.load(std::memory_order_relaxed)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    drain(nullptr);
    exchange_.collect();
    if (exchange_.waiting()) continue;  // the loop has not taken the last one
    double drift = 0.0;
    if (drift_count_ == drift_z2_.size()) {
      for (double z2 : drift_z2_) drift += z2;
      drift /= static_cast<double>(drift_z2_.size());
    }
    const bool drifted = options_.drift_threshold > 0.0 && drift > options_.drift_threshold;
    const bool requested = requested_.exchange(false, std::memory_order_relaxed);
    if (clock::now() - last >= period || drifted || requested) {
      if (drifted) drift_refits_.fetch_add(1, std::memory_order_relaxed);
      refit();
      last = clock::now();
    }
  }
}

}  // namespace gpcomp::train
