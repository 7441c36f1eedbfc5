#include "gpcomp/train/cross_validation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <span>
#include <stdexcept>

#include "gpcomp/train/cholesky.hpp"
#include "gpcomp/train/evaluation.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "detail/parallel.hpp"

namespace gpcomp::train {
using runtime::BasisFamily;
using runtime::Kernel;
using runtime::Model;
using runtime::ModelEncoding;
using runtime::OutputModel;
using runtime::model_from_bytes;
using runtime::model_to_bytes;


const char* fold_scheme_name(FoldScheme scheme) { return scheme == FoldScheme::blocked ? "blocked" : "random"; }

FoldScheme fold_scheme_from_name(const std::string& name) {
  if (name == "blocked") return FoldScheme::blocked;
  if (name == "random") return FoldScheme::random;
  throw Error(ErrorCode::usage, std::string("unknown fold scheme '").append(name).append("' (blocked or random)"));
}

std::vector<Fold> make_folds(Eigen::Index rows, int k, FoldScheme scheme, std::uint64_t seed) {
  if (k < 2 || static_cast<Eigen::Index>(k) > rows) {
    throw Error(ErrorCode::usage, "folds must be between 2 and the number of rows (" + std::to_string(rows) +
                                      "), got " + std::to_string(k));
  }
  std::vector<Eigen::Index> order(static_cast<std::size_t>(rows));
  for (Eigen::Index i = 0; i < rows; ++i) order[static_cast<std::size_t>(i)] = i;
  if (scheme == FoldScheme::random) {
    // Fisher-Yates with our own index draw, so the permutation is the same on every platform.
    std::mt19937_64 rng(seed);
    for (std::size_t i = order.size(); i > 1; --i) {
      const std::size_t j = static_cast<std::size_t>(rng() % i);
      std::swap(order[i - 1], order[j]);
    }
  }
  std::vector<Fold> folds(static_cast<std::size_t>(k));
  std::vector<int> fold_of(static_cast<std::size_t>(rows));
  for (int f = 0; f < k; ++f) {
    const Eigen::Index begin = rows * f / k, end = rows * (f + 1) / k;
    for (Eigen::Index p = begin; p < end; ++p) fold_of[static_cast<std::size_t>(order[static_cast<std::size_t>(p)])] = f;
  }
  for (Eigen::Index i = 0; i < rows; ++i) {
    const int f = fold_of[static_cast<std::size_t>(i)];
    for (int g = 0; g < k; ++g) {
      (g == f ? folds[static_cast<std::size_t>(g)].test : folds[static_cast<std::size_t>(g)].train).push_back(i);
    }
  }
  return folds;
}

std::vector<Fold> make_run_folds(const Eigen::VectorXd& labels, int k) {
  std::vector<Eigen::Index> run_start;  // first row of each run
  for (Eigen::Index i = 0; i < labels.size(); ++i) {
    if (i == 0 || labels[i] != labels[i - 1]) run_start.push_back(i);
  }
  const auto runs = static_cast<Eigen::Index>(run_start.size());
  if (k < 2 || static_cast<Eigen::Index>(k) > runs) {
    throw Error(ErrorCode::usage, "folds must be between 2 and the number of runs (" + std::to_string(runs) +
                                      "), got " + std::to_string(k));
  }
  run_start.push_back(labels.size());
  std::vector<Fold> folds(static_cast<std::size_t>(k));
  for (int f = 0; f < k; ++f) {
    const Eigen::Index first_run = runs * f / k, end_run = runs * (f + 1) / k;
    for (Eigen::Index i = 0; i < labels.size(); ++i) {
      const bool test = i >= run_start[static_cast<std::size_t>(first_run)] && i < run_start[static_cast<std::size_t>(end_run)];
      (test ? folds[static_cast<std::size_t>(f)].test : folds[static_cast<std::size_t>(f)].train).push_back(i);
    }
  }
  return folds;
}

std::vector<Fold> guard_folds(std::vector<Fold> folds, const Eigen::Ref<const Eigen::VectorXd>& time, const TimeRuns& runs,
                              double guard) {
  if (!(guard > 0.0)) return folds;
  std::vector<int> run_of(static_cast<std::size_t>(time.size()), -1);
  for (std::size_t r = 0; r < runs.runs.size(); ++r) {
    for (Eigen::Index i = runs.runs[r].begin; i < std::min(runs.runs[r].end, time.size()); ++i) {
      run_of[static_cast<std::size_t>(i)] = static_cast<int>(r);
    }
  }
  const auto run = [&](Eigen::Index i) {
    if (i < 0 || i >= time.size() || run_of[static_cast<std::size_t>(i)] < 0) {
      throw Error(ErrorCode::usage, "guard_folds: row " + std::to_string(i) + " is in no run of the time column");
    }
    return run_of[static_cast<std::size_t>(i)];
  };
  for (Fold& fold : folds) {
    // The test times of each run, increasing (a run's times increase with its rows).
    std::vector<std::vector<double>> test_times(runs.runs.size());
    for (const Eigen::Index i : fold.test) test_times[static_cast<std::size_t>(run(i))].push_back(time[i]);
    std::vector<Eigen::Index> kept;
    for (const Eigen::Index i : fold.train) {
      const std::vector<double>& t = test_times[static_cast<std::size_t>(run(i))];
      const auto after = std::lower_bound(t.begin(), t.end(), time[i]);
      const bool near = (after != t.end() && *after - time[i] < guard) || (after != t.begin() && time[i] - *(after - 1) < guard);
      if (!near) kept.push_back(i);
    }
    fold.train = std::move(kept);
  }
  return folds;
}

std::vector<std::string> split_kernel_list(std::string_view text) {
  std::vector<std::string> kernels;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find(';', start);
    std::string_view item = text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
    while (!item.empty() && (item.front() == ' ' || item.front() == '\t')) item.remove_prefix(1);
    while (!item.empty() && (item.back() == ' ' || item.back() == '\t')) item.remove_suffix(1);
    if (item.empty()) throw Error(ErrorCode::usage, "empty kernel in the list '" + std::string(text) + "'");
    kernels.emplace_back(item);
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return kernels;
}

Dataset subset_rows(const Dataset& data, const std::vector<Eigen::Index>& rows) {
  Dataset out;
  out.input_names = data.input_names;
  out.output_names = data.output_names;
  out.source = data.source;
  out.inputs.resize(static_cast<Eigen::Index>(rows.size()), data.input_dim());
  out.outputs.resize(static_cast<Eigen::Index>(rows.size()), data.output_dim());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    out.inputs.row(static_cast<Eigen::Index>(r)) = data.inputs.row(rows[r]);
    out.outputs.row(static_cast<Eigen::Index>(r)) = data.outputs.row(rows[r]);
  }
  // Times and run labels go with their rows (empty stays empty).
  const auto pick = [&](const Eigen::VectorXd& v) {
    Eigen::VectorXd picked(v.size() == 0 ? 0 : static_cast<Eigen::Index>(rows.size()));
    for (Eigen::Index r = 0; r < picked.size(); ++r) picked[r] = v[rows[static_cast<std::size_t>(r)]];
    return picked;
  };
  out.time = pick(data.time);
  out.run_labels = pick(data.run_labels);
  return out;
}

Spread spread_of(const std::vector<double>& values) {
  Spread s;
  if (values.empty()) return s;
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(values.size());
  if (values.size() > 1) {
    double ss = 0.0;
    for (double v : values) ss += (v - s.mean) * (v - s.mean);
    s.sd = std::sqrt(ss / static_cast<double>(values.size() - 1));
  }
  return s;
}

namespace {

TrainingMoments moments_of(const Eigen::Ref<const Eigen::VectorXd>& y) {
  TrainingMoments m;
  m.mean = y.mean();
  m.variance = (y.array() - m.mean).square().mean();
  return m;
}

// Fits on the training rows and scores the test rows, one OutputMetrics per output, with the
// training fold's moments as MSLL's trivial model.
std::vector<OutputMetrics> score_fold(const Dataset& data, const Fold& fold, const FitOptions& options) {
  const Dataset train = subset_rows(data, fold.train);
  const Dataset test = subset_rows(data, fold.test);
  FitResult fit = fit_gp(train, options);
  std::vector<TrainingMoments> moments;
  for (Eigen::Index o = 0; o < data.output_dim(); ++o) moments.push_back(moments_of(train.outputs.col(o)));
  return evaluate(std::make_shared<const Model>(std::move(fit.model)), test, moments).metrics;
}

void add_loo(const Dataset& data, const FitOptions& options, KernelCvResult& result) {
  const Model& model = result.model;
  require_exact_gp(model.method, "CrossValidationOptions::with_loo");
  double msll = 0.0, smse = 0.0;
  for (Eigen::Index o = 0; o < data.output_dim(); ++o) {
    const OutputModel& om = model.outputs[static_cast<std::size_t>(o)];
    const Eigen::VectorXd y = data.outputs.col(o);
    const Eigen::VectorXd z = (y.array() - om.target_mean) / om.target_scale;
    ExactGpOptions gp_options;
    gp_options.jitter = options.jitter;
    gp_options.threads = 1;
    ExactGp gp(om.kernel, model.training_inputs, z, gp_options);
    const LooResult loo = gp.leave_one_out(om.log_parameters);
    const Eigen::VectorXd mean = (loo.means.array() * om.target_scale + om.target_mean).matrix();
    const Eigen::VectorXd var = (loo.variances.array() * om.target_scale * om.target_scale).matrix();
    const Eigen::VectorXd sd = var.array().sqrt();
    result.loo.push_back(compute_output_metrics(std::span<const double>(y.data(), static_cast<std::size_t>(y.size())),
                                                std::span<const double>(mean.data(), static_cast<std::size_t>(mean.size())),
                                                std::span<const double>(sd.data(), static_cast<std::size_t>(sd.size())),
                                                moments_of(y), om.name));
    msll += result.loo.back().msll;
    smse += result.loo.back().smse;
    result.loo_means.push_back(mean);
    result.loo_variances.push_back(var);
  }
  result.loo_msll = msll / static_cast<double>(data.output_dim());
  result.loo_smse = smse / static_cast<double>(data.output_dim());
}

// ---------------------------------------------------------------- task results as bytes

// What one task left: its fold's metrics, the all-data fit, or the error it threw (code -1: not a
// gpcomp::Error).
struct TaskError {
  int code = -1;
  std::string message;
};

// Native byte order and widths: the processes of one job run the same build.
class ByteWriter {
 public:
  void put(std::uint64_t v) { raw(&v, sizeof v); }
  void put(double v) { raw(&v, sizeof v); }
  void put(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    bytes_.append(s);
  }
  std::string take() { return std::move(bytes_); }

 private:
  void raw(const void* p, std::size_t n) { bytes_.append(static_cast<const char*>(p), n); }
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  bool done() const { return at_ == bytes_.size(); }
  std::uint64_t u64() { return raw<std::uint64_t>(); }
  // A count of items of at least `item_bytes` each that must still follow.
  std::size_t count(std::size_t item_bytes) {
    const std::uint64_t n = u64();
    if (n > (bytes_.size() - at_) / item_bytes) throw std::runtime_error("cross_validate: a process sent a truncated task result");
    return static_cast<std::size_t>(n);
  }
  double f64() { return raw<double>(); }
  std::string text() {
    const std::size_t n = static_cast<std::size_t>(u64());
    need(n);
    std::string s = bytes_.substr(at_, n);
    at_ += n;
    return s;
  }

 private:
  void need(std::size_t n) const {
    if (bytes_.size() - at_ < n) throw std::runtime_error("cross_validate: a process sent a truncated task result");
  }
  template <class T>
  T raw() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  const std::string& bytes_;
  std::size_t at_ = 0;
};

// The doubles of OutputMetrics, in one list for writing and reading.
template <class Visit>
void metric_fields(OutputMetrics& m, Visit&& visit) {
  for (auto* v : {&m.target_mean, &m.target_variance, &m.mse, &m.rmse, &m.mae, &m.max_abs_error, &m.smse,
                  &m.r_squared, &m.explained_vs_zero, &m.mean_std, &m.nlpd, &m.msll, &m.coverage_1sigma,
                  &m.coverage_2sigma}) {
    visit(*v);
  }
}

enum TaskKind : std::uint64_t { fold_metrics = 0, all_data_fit = 1, task_error = 2 };

void write_metrics(ByteWriter& w, const std::vector<OutputMetrics>& outputs) {
  w.put(static_cast<std::uint64_t>(outputs.size()));
  for (OutputMetrics m : outputs) {  // a copy: metric_fields hands out pointers to change
    w.put(m.name);
    w.put(static_cast<std::uint64_t>(m.count));
    w.put(static_cast<std::uint64_t>(m.has_std));
    metric_fields(m, [&](double& v) { w.put(v); });
    w.put(static_cast<std::uint64_t>(m.calibration.size()));
    for (const CalibrationPoint& c : m.calibration) {
      w.put(c.nominal);
      w.put(c.empirical);
    }
  }
}

std::vector<OutputMetrics> read_metrics(ByteReader& r) {
  std::vector<OutputMetrics> outputs(r.count(8));
  for (OutputMetrics& m : outputs) {
    m.name = r.text();
    m.count = static_cast<std::size_t>(r.u64());
    m.has_std = r.u64() != 0;
    metric_fields(m, [&](double& v) { v = r.f64(); });
    m.calibration.resize(r.count(16));
    for (CalibrationPoint& c : m.calibration) {
      c.nominal = r.f64();
      c.empirical = r.f64();
    }
  }
  return outputs;
}

TaskError error_of(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const Error& error) {
    return {static_cast<int>(error.code()), error.what()};
  } catch (const std::exception& error) {
    return {-1, error.what()};
  } catch (...) {
    return {-1, "unknown error"};
  }
}

void summarise(KernelCvResult& r, const std::vector<std::string>& output_names) {
  const std::size_t outputs = output_names.size();
  std::vector<double> fold_msll, fold_smse;
  for (const auto& fold : r.folds) {
    double msll = 0.0, smse = 0.0;
    for (const OutputMetrics& m : fold) {
      msll += m.msll;
      smse += m.smse;
    }
    fold_msll.push_back(msll / static_cast<double>(outputs));
    fold_smse.push_back(smse / static_cast<double>(outputs));
  }
  r.msll = spread_of(fold_msll);
  r.smse = spread_of(fold_smse);
  for (std::size_t o = 0; o < outputs; ++o) {
    OutputCvSummary s;
    s.name = output_names[o];
    std::vector<double> msll, smse, rmse, nlpd;
    for (const auto& fold : r.folds) {
      msll.push_back(fold[o].msll);
      smse.push_back(fold[o].smse);
      rmse.push_back(fold[o].rmse);
      nlpd.push_back(fold[o].nlpd);
    }
    s.msll = spread_of(msll);
    s.smse = spread_of(smse);
    s.rmse = spread_of(rmse);
    s.nlpd = spread_of(nlpd);
    r.outputs.push_back(std::move(s));
  }
}

// The usage errors cross_validate reports before any fit.
void check_request(const Dataset& data, const std::vector<std::string>& kernels, const FitOptions& base,
                   const std::vector<Fold>& folds, const CrossValidationOptions& options) {
  if (kernels.empty()) throw Error(ErrorCode::usage, "no kernels to cross-validate");
  if (options.with_kfold && folds.empty()) throw Error(ErrorCode::usage, "no folds to cross-validate");
  if (!options.with_kfold && !options.with_loo) throw Error(ErrorCode::usage, "neither K-fold nor leave-one-out asked for");
  if (options.with_loo && !options.with_all_data_fit) {
    throw Error(ErrorCode::usage, "CrossValidationOptions::with_loo needs the all-data fit (with_all_data_fit)");
  }
  if (options.threads < 0) {
    throw Error(ErrorCode::usage, "CrossValidationOptions::threads must be at least 0 (0: all hardware threads)");
  }
  // Before any fit; an automatic method is checked on the all-data fit (add_loo).
  if (options.with_loo && base.method) require_exact_gp(*base.method, "CrossValidationOptions::with_loo");
  if (options.with_loo && base.noise != FitOptions::Noise::white) {
    throw Error(ErrorCode::usage, "CrossValidationOptions::with_loo takes white noise: leave-one-out would predict each row from "
                                  "its neighbours' correlated noise (FitOptions::noise)");
  }
  if (options.with_loo && base.basis != BasisFamily::none) {
    throw Error(ErrorCode::usage, "CrossValidationOptions::with_loo with explicit basis functions is not supported yet");
  }
  for (const Fold& fold : folds) {
    for (Eigen::Index i : fold.test) {
      if (i < 0 || i >= data.rows()) throw Error(ErrorCode::usage, "fold row index out of range");
    }
    for (Eigen::Index i : fold.train) {
      if (i < 0 || i >= data.rows()) throw Error(ErrorCode::usage, "fold row index out of range");
    }
  }
}

// The (kernel, fold) tasks: task t is kernel t / per_kernel, fold t % per_kernel; the last of
// each kernel (fold == fold_count) is the all-data fit.
struct TaskPlan {
  int fold_count = 0;
  int per_kernel = 1;
  int tasks = 0;
  const TaskSplit* split = nullptr;  // nullptr: one process runs every task
  std::vector<int> own;              // the tasks this process runs

  std::size_t kernel_of(int t) const { return static_cast<std::size_t>(t / per_kernel); }
  int fold_of(int t) const { return t % per_kernel; }
};

TaskPlan plan_tasks(std::size_t kernels, std::size_t folds, const CrossValidationOptions& options) {
  TaskPlan plan;
  plan.fold_count = options.with_kfold ? static_cast<int>(folds) : 0;
  plan.per_kernel = plan.fold_count + (options.with_all_data_fit ? 1 : 0);
  plan.tasks = plan.per_kernel * static_cast<int>(kernels);
  plan.split = options.split && options.split->processes() > 1 ? options.split : nullptr;
  for (int t = 0; t < plan.tasks; ++t) {
    if (!plan.split || plan.split->runs(t)) plan.own.push_back(t);
  }
  return plan;
}

// The result with each kernel's canonical spec and room for its folds, before any fit.
CrossValidationResult empty_result(const Dataset& data, const std::vector<std::string>& kernels,
                                   const std::vector<Fold>& folds, int fold_count) {
  CrossValidationResult result;
  result.folds = folds;
  result.kernels.resize(kernels.size());
  for (std::size_t k = 0; k < kernels.size(); ++k) {
    result.kernels[k].kernel = Kernel::parse(kernels[k], static_cast<int>(data.input_dim())).spec();
  }
  for (auto& r : result.kernels) r.folds.resize(static_cast<std::size_t>(fold_count));
  return result;
}

// Runs this process's tasks on the pool, each into its slot of result; returns each task's
// exception (null where it succeeded), indexed by task.
std::vector<std::exception_ptr> run_tasks(const Dataset& data, const std::vector<std::string>& kernels,
                                          const FitOptions& base, const std::vector<Fold>& folds,
                                          const CrossValidationOptions& options, const TaskPlan& plan,
                                          CrossValidationResult& result) {
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(plan.tasks));
  std::mutex progress_mutex;
  int finished = 0;
  detail::parallel_chunks(static_cast<int>(plan.own.size()), options.threads, [&](int i) {
    const int t = plan.own[static_cast<std::size_t>(i)];
    const std::size_t k = plan.kernel_of(t);
    const int f = plan.fold_of(t);
    KernelCvResult& r = result.kernels[k];
    // Called with progress_mutex held.
    const auto progress_event = [&](CvProgress::Event kind) {
      CvProgress event;
      event.event = kind;
      event.kernel = r.kernel;
      event.kernel_index = static_cast<int>(k);
      event.fold = f < plan.fold_count ? f : -1;
      event.finished = finished;
      event.total = static_cast<int>(plan.own.size());
      return event;
    };
    try {
      FitOptions fit_options = base;
      fit_options.kernel = kernels[k];
      fit_options.threads = 1;
      fit_options.progress = nullptr;
      if (options.progress) {
        // The fit's evaluations, forwarded under the same lock as the finished-fit events, so the
        // callback never runs twice at once.
        fit_options.progress = [&, progress_event](const FitProgress& p) {
          std::lock_guard<std::mutex> lock(progress_mutex);
          CvProgress event = progress_event(CvProgress::Event::fit_progress);
          event.fit = p;
          options.progress(event);
        };
      }
      if (f < plan.fold_count) {
        r.folds[static_cast<std::size_t>(f)] = score_fold(data, folds[static_cast<std::size_t>(f)], fit_options);
      } else {
        FitResult fit = fit_gp(data, fit_options);
        double lml = 0.0;
        for (const OutputFitReport& o : fit.outputs) lml += o.log_marginal_likelihood;
        r.log_marginal_likelihood = lml;
        r.model = std::move(fit.model);
      }
    } catch (...) {
      errors[static_cast<std::size_t>(t)] = std::current_exception();
    }
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      ++finished;
      options.progress(progress_event(CvProgress::Event::fit_finished));
    }
  });
  return errors;
}

// This process's task results as one record each: the task, its kind, then its metrics, its
// all-data fit or its error. Each result is encoded on its own, so that a failure to encode it
// (memory) is that task's error and this process still reaches share() with the others.
std::string encode_own_results(const TaskPlan& plan, const std::vector<std::exception_ptr>& errors,
                               const CrossValidationResult& result) {
  std::string mine;
  for (const int t : plan.own) {
    const std::size_t k = plan.kernel_of(t);
    const int f = plan.fold_of(t);
    ByteWriter record;
    record.put(static_cast<std::uint64_t>(t));
    std::exception_ptr failure = errors[static_cast<std::size_t>(t)];
    if (!failure) {
      try {
        ByteWriter result_bytes = record;
        if (f < plan.fold_count) {
          result_bytes.put(std::uint64_t{fold_metrics});
          write_metrics(result_bytes, result.kernels[k].folds[static_cast<std::size_t>(f)]);
        } else {
          result_bytes.put(std::uint64_t{all_data_fit});
          result_bytes.put(result.kernels[k].log_marginal_likelihood);
          result_bytes.put(model_to_bytes(result.kernels[k].model, ModelEncoding::cbor));
        }
        mine.append(result_bytes.take());
        continue;
      } catch (...) {
        failure = std::current_exception();
      }
    }
    const TaskError error = error_of(failure);
    record.put(std::uint64_t{task_error});
    record.put(static_cast<std::uint64_t>(static_cast<std::int64_t>(error.code)));
    record.put(error.message);
    mine.append(record.take());
  }
  return mine;
}

// Every process's records (indexed by process) into result; returns each task's error, indexed
// by task. Throws std::runtime_error where a record is not one or a task's result is missing.
std::vector<std::optional<TaskError>> decode_shared_results(const std::vector<std::string>& shared, const TaskPlan& plan,
                                                            CrossValidationResult& result) {
  const int tasks = plan.tasks, per_kernel = plan.per_kernel, fold_count = plan.fold_count;
  std::vector<std::optional<TaskError>> failed(static_cast<std::size_t>(tasks));
  std::vector<bool> received(static_cast<std::size_t>(tasks), false);
  for (std::size_t p = 0; p < shared.size(); ++p) {
    ByteReader in(shared[p]);
    while (!in.done()) {
      const std::uint64_t t = in.u64();
      const std::uint64_t kind = in.u64();
      const int f = static_cast<int>(t % static_cast<std::uint64_t>(per_kernel));
      // Each task once, from the process that runs it, of the kind its slot holds.
      if (t >= static_cast<std::uint64_t>(tasks) || static_cast<std::size_t>(plan.split->runner(static_cast<long long>(t))) != p || received[static_cast<std::size_t>(t)] ||
          kind > task_error || (kind != task_error && (kind == fold_metrics) != (f < fold_count))) {
        throw std::runtime_error("cross_validate: process " + std::to_string(p) + " sent a task result that is not one");
      }
      received[static_cast<std::size_t>(t)] = true;
      KernelCvResult& r = result.kernels[static_cast<std::size_t>(t) / static_cast<std::size_t>(per_kernel)];
      if (kind == task_error) {
        TaskError error;
        error.code = static_cast<int>(static_cast<std::int64_t>(in.u64()));
        error.message = in.text();
        failed[static_cast<std::size_t>(t)] = std::move(error);
      } else if (kind == fold_metrics) {
        r.folds[static_cast<std::size_t>(f)] = read_metrics(in);
      } else {
        r.log_marginal_likelihood = in.f64();
        const std::string bytes = in.text();
        r.model = model_from_bytes(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                                                   bytes.size()),
                                    ModelEncoding::cbor, "a task result");
      }
    }
  }
  if (std::find(received.begin(), received.end(), false) != received.end()) {
    throw std::runtime_error("cross_validate: a task's result did not arrive");
  }
  return failed;
}

// Every process's results to every process; then the first failing task, in task order, fails
// every process alike.
void share_results(const TaskPlan& plan, const std::vector<std::exception_ptr>& errors, CrossValidationResult& result) {
  const std::vector<std::string> shared = plan.split->share(encode_own_results(plan, errors, result));
  for (const std::optional<TaskError>& error : decode_shared_results(shared, plan, result)) {
    if (!error) continue;
    if (error->code < 0) throw std::runtime_error(error->message);
    throw Error(static_cast<ErrorCode>(error->code), error->message);
  }
}

// Ranking: finite scores ascending (ties keep the given order), then the others as given.
void rank_kernels(const CrossValidationOptions& options, CrossValidationResult& result) {
  const auto score = [&](int k) {
    const KernelCvResult& r = result.kernels[static_cast<std::size_t>(k)];
    return options.with_kfold ? r.msll.mean : r.loo_msll;
  };
  for (int k = 0; k < static_cast<int>(result.kernels.size()); ++k) result.ranking.push_back(k);
  std::stable_sort(result.ranking.begin(), result.ranking.end(), [&](int a, int b) {
    const double x = score(a), y = score(b);
    if (std::isfinite(x) != std::isfinite(y)) return std::isfinite(x);
    return std::isfinite(x) && x < y;
  });
  result.best = result.ranking.front();
}

}  // namespace

CrossValidationResult cross_validate(const Dataset& data, const std::vector<std::string>& kernels,
                                     const FitOptions& base, const std::vector<Fold>& folds,
                                     const CrossValidationOptions& options) {
  check_request(data, kernels, base, folds, options);
  const TaskPlan plan = plan_tasks(kernels.size(), folds.size(), options);
  CrossValidationResult result = empty_result(data, kernels, folds, plan.fold_count);

  // BLAS single-threaded for the whole run, the LOO pass included, so the results do not depend
  // on the thread count.
  const SingleThreadedLinearAlgebra single_threaded_blas;

  const std::vector<std::exception_ptr> errors = run_tasks(data, kernels, base, folds, options, plan, result);
  if (!plan.split) {
    for (const std::exception_ptr& e : errors) {
      if (e) std::rethrow_exception(e);
    }
  } else {
    share_results(plan, errors, result);
  }
  // Leave-one-out, after the pool (one N x N factorisation per kernel and output).
  if (options.with_loo) {
    FitOptions loo_options = base;
    for (auto& r : result.kernels) add_loo(data, loo_options, r);
  }
  for (auto& r : result.kernels) summarise(r, data.output_names);
  rank_kernels(options, result);
  return result;
}

nlohmann::json cross_validation_to_json(const CrossValidationResult& cv) {
  using nlohmann::json;
  const auto spread = [](const Spread& s) { return json{{"mean", s.mean}, {"sd", s.sd}}; };
  json list = json::array();
  for (std::size_t rank = 0; rank < cv.ranking.size(); ++rank) {
    const int index = cv.ranking[rank];
    const KernelCvResult& r = cv.kernels[static_cast<std::size_t>(index)];
    json outputs = json::array();
    for (const OutputCvSummary& o : r.outputs) {
      outputs.push_back({{"name", o.name}, {"msll", spread(o.msll)}, {"smse", spread(o.smse)},
                         {"rmse", spread(o.rmse)}, {"nlpd", spread(o.nlpd)}});
    }
    json per_fold = json::array();
    for (const auto& fold : r.folds) {
      json metrics = json::array();
      for (const OutputMetrics& m : fold) metrics.push_back(metrics_to_json(m));
      per_fold.push_back(std::move(metrics));
    }
    json entry = {{"kernel", r.kernel},
                  {"rank", rank + 1},
                  {"best", index == cv.best},
                  {"msll", spread(r.msll)},
                  {"smse", spread(r.smse)},
                  {"log_marginal_likelihood", r.log_marginal_likelihood},
                  {"outputs", std::move(outputs)},
                  {"folds", std::move(per_fold)}};
    if (!r.loo.empty()) {
      json loo = json::array();
      for (const OutputMetrics& m : r.loo) loo.push_back(metrics_to_json(m));
      entry["loo"] = {{"msll", r.loo_msll}, {"smse", r.loo_smse}, {"outputs", std::move(loo)}};
    }
    list.push_back(std::move(entry));
  }
  json fold_sizes = json::array();
  for (const Fold& f : cv.folds) fold_sizes.push_back(f.test.size());
  return {{"best", cv.kernels.empty() ? json(nullptr) : json(cv.kernels[static_cast<std::size_t>(cv.best)].kernel)},
          {"fold_sizes", std::move(fold_sizes)},
          {"kernels", std::move(list)}};
}

}  // namespace gpcomp::train
