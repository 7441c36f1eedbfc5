// Predictor::predict and prior_variance allocate nothing: many predictions (mean, mean + variance,
// prior variance; pointer and span forms; the error paths too, the batch form's included: it
// allocates its work buffers only once the input has been checked) are made with every heap entry point counted, and the count
// must stay zero. The C API's gpcomp_predict is counted the same way. noexcept is checked at
// compile time.
//
// How allocations are counted:
//  * every form of the global operator new / new[] (plain, nothrow, aligned, aligned nothrow) is
//    replaced below and counts a call; the matching operator delete forms release the memory.
//    This catches the standard library (std::vector, std::string, std::function, ...).
//  * Eigen does not use operator new for its dynamic storage: it calls std::malloc (through its
//    aligned_malloc). So, on glibc and without AddressSanitizer, malloc, calloc, realloc,
//    memalign, posix_memalign, aligned_alloc, valloc and pvalloc are also interposed here: the
//    definitions in this executable take precedence over libc's, count a call and forward to
//    glibc's own allocator (__libc_malloc, ...). Under AddressSanitizer (which intercepts malloc
//    itself) only the operator new count is active; the MallocIsCounted test then skips.
// A sanity test makes sure that both counters do see a deliberate allocation.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iostream>
#include <thread>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/train/basis.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/exact_gp.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/runtime/c_api.h"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/local_gp.hpp"
#include "gpcomp/runtime/online_gp.hpp"
#include "gpcomp/train/online_retraining.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/standardization.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define GPCOMP_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GPCOMP_TEST_ASAN 1
#endif
#endif
#if defined(__GLIBC__) && !defined(GPCOMP_TEST_ASAN)
#define GPCOMP_TEST_COUNT_MALLOC 1
#endif

// ------------------------------------------------------------------ counting allocator

namespace {

// Counted only while `counting` is set, so gtest's own bookkeeping outside the measured window
// does not matter. Plain atomics: no allocation, usable before main().
// Only the thread that armed the counters counts (the retraining test's background thread
// allocates freely while the loop thread is measured). A constant-initialised thread_local of the
// executable lives in the static TLS block: reading it allocates nothing.
std::atomic<bool> counting{false};
std::atomic<long> new_calls{0};
std::atomic<long> malloc_calls{0};
std::atomic<long> free_calls{0};  // of non-null pointers, with malloc counting
thread_local bool counted_thread = false;

bool counts_here() noexcept { return counting.load(std::memory_order_relaxed) && counted_thread; }

void count_new() noexcept {
  if (counts_here()) new_calls.fetch_add(1, std::memory_order_relaxed);
}

void* allocate(std::size_t size) noexcept { return std::malloc(size == 0 ? 1 : size); }

void* allocate_aligned(std::size_t size, std::align_val_t alignment) noexcept {
  const auto a = static_cast<std::size_t>(alignment);
  const std::size_t rounded = (size + a - 1) / a * a;  // aligned_alloc wants a multiple of a
  return std::aligned_alloc(a, rounded == 0 ? a : rounded);
}

}  // namespace

void* operator new(std::size_t size) {
  count_new();
  if (void* p = allocate(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  count_new();
  if (void* p = allocate(size)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  count_new();
  return allocate(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  count_new();
  return allocate(size);
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  count_new();
  if (void* p = allocate_aligned(size, alignment)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  count_new();
  if (void* p = allocate_aligned(size, alignment)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  count_new();
  return allocate_aligned(size, alignment);
}
void* operator new[](std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  count_new();
  return allocate_aligned(size, alignment);
}
// These replacements pair the replaced operator new (which calls malloc) with free, which is
// correct; GCC 12 at -O1 cannot see that pairing and warns (-Wmismatched-new-delete).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
#pragma GCC diagnostic pop

#if GPCOMP_TEST_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* __libc_valloc(std::size_t);
void* __libc_pvalloc(std::size_t);
void __libc_free(void*);
}

namespace {
void count_malloc() noexcept {
  if (counts_here()) malloc_calls.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) noexcept {
  count_malloc();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  count_malloc();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  count_malloc();
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  count_malloc();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  count_malloc();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  count_malloc();
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t size) noexcept {
  count_malloc();
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) noexcept {
  count_malloc();
  return __libc_pvalloc(size);
}
void free(void* p) noexcept {
  if (p != nullptr && counts_here()) free_calls.fetch_add(1, std::memory_order_relaxed);
  __libc_free(p);
}
}  // extern "C"
#endif

namespace gpcomp::train {
using runtime::AddTrigger;
using runtime::BasisFamily;
using runtime::Kernel;
using runtime::Model;
using runtime::OnlineGp;
using runtime::LocalGp;
using runtime::LocalOptions;
using runtime::OnlineOptions;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::Standardization;
using runtime::VarianceKind;
using runtime::compensation_error_bound;
using runtime::error_bound_covers;
using runtime::predict_status_message;
using runtime::save_model;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// ------------------------------------------------------------------ compile-time noexcept

static_assert(noexcept(std::declval<Predictor&>().predict(std::declval<const double*>(), std::declval<double*>())));
static_assert(noexcept(std::declval<Predictor&>().predict(std::declval<const double*>(), std::declval<double*>(),
                                                          std::declval<double*>())));
static_assert(noexcept(std::declval<Predictor&>().predict(std::declval<std::span<const double>>(),
                                                          std::declval<std::span<double>>())));
static_assert(noexcept(std::declval<Predictor&>().predict(std::declval<std::span<const double>>(),
                                                          std::declval<std::span<double>>(),
                                                          std::declval<std::span<double>>())));
// The batch forms take Eigen::Ref by value, whose (potentially throwing) copy would make a
// noexcept(call) expression false; binding them to noexcept member pointers checks the functions.
using BatchMeans = PredictStatus (Predictor::*)(const Eigen::Ref<const MatrixXd>&, Eigen::Ref<MatrixXd>, int) noexcept;
using BatchMeansVariances = PredictStatus (Predictor::*)(const Eigen::Ref<const MatrixXd>&, Eigen::Ref<MatrixXd>,
                                                         Eigen::Ref<MatrixXd>, int) noexcept;
static_assert(noexcept(std::declval<Predictor&>().prior_variance(std::declval<const double*>(), std::declval<double*>())));
static_assert(noexcept(std::declval<Predictor&>().prior_variance(std::declval<std::span<const double>>(),
                                                                 std::declval<std::span<double>>())));
[[maybe_unused]] constexpr BatchMeans batch_means_is_noexcept = &Predictor::predict_batch;
[[maybe_unused]] constexpr BatchMeansVariances batch_variances_is_noexcept = &Predictor::predict_batch;
static_assert(noexcept(predict_status_message(PredictStatus::ok)));
static_assert(noexcept(std::declval<OnlineGp&>().add(std::declval<const double*>(), std::declval<const double*>())));
static_assert(noexcept(std::declval<OnlineGp&>().predict(std::declval<const double*>(), std::declval<double*>(),
                                                         std::declval<double*>())));
static_assert(noexcept(std::declval<OnlineGp&>().refactor()));
static_assert(noexcept(std::declval<LocalGp&>().add(std::declval<const double*>(), std::declval<const double*>())));
static_assert(noexcept(std::declval<LocalGp&>().predict(std::declval<const double*>(), std::declval<double*>(),
                                                        std::declval<double*>())));
static_assert(noexcept(gpcomp_predict(nullptr, nullptr, nullptr, nullptr)));
static_assert(noexcept(gpcomp_model_load(nullptr)));
static_assert(noexcept(gpcomp_model_free(nullptr)));
static_assert(noexcept(gpcomp_input_dim(nullptr)));
static_assert(noexcept(gpcomp_input_name(nullptr, 0)));

// ------------------------------------------------------------------ measurement

struct Counts {
  long news = 0;
  long mallocs = 0;
  long frees = 0;  // counted with malloc (glibc, no AddressSanitizer) only
};

// Runs f with the counters armed and returns what it allocated.
template <class F>
Counts count_allocations(F&& f) {
  new_calls = 0;
  malloc_calls = 0;
  free_calls = 0;
  counted_thread = true;
  counting = true;
  std::forward<F>(f)();
  counting = false;
  counted_thread = false;
  return {new_calls.load(), malloc_calls.load(), free_calls.load()};
}

// Keeps the compiler from removing an allocation whose result is unused.
void escape(void* p) { asm volatile("" : : "g"(p) : "memory"); }

using test_support::random_normal;

// One output per kernel spec, at fixed hyperparameters, posterior through ExactGp.
std::shared_ptr<const Model> make_model(Index n, Index d, const std::vector<std::string>& specs, bool with_variance) {
  auto model = std::make_shared<Model>();
  const MatrixXd raw = 2.0 * random_normal(n, d, 7).array() + 1.0;
  for (Index k = 0; k < d; ++k) model->input_names.push_back(std::string("x").append(std::to_string(k)));
  model->input_standardization = fit_standardization(raw);
  model->training_inputs = standardize(raw, model->input_standardization);
  for (std::size_t o = 0; o < specs.size(); ++o) {
    const Kernel kernel = Kernel::parse(specs[o], static_cast<int>(d));
    VectorXd y = model->training_inputs.array().sin().rowwise().sum();
    y += 0.05 * random_normal(n, 1, 11 + static_cast<unsigned>(o)).col(0);
    const Standardization t = fit_standardization(y);
    const VectorXd ys = standardize(y, t).col(0);
    VectorXd theta = VectorXd::Constant(kernel.parameter_count() + 1, 0.2);
    theta[theta.size() - 1] = std::log(0.01);
    ExactGp gp(kernel, model->training_inputs, ys);
    const ExactPosterior post = gp.posterior(theta);
    model->outputs.push_back(test_support::output_model(std::string("y").append(std::to_string(o)), kernel, theta,
                                                        t.mean[0], t.scale[0], post, with_variance));
  }
  return model;
}

// A sparse model (fitc / vfe, M = 40) from fit_gp at its data-driven start.
std::shared_ptr<const Model> make_sparse_model(Index n, Index d, const std::string& spec, const std::string& method) {
  const MatrixXd x = random_normal(n, d, 17);
  MatrixXd y(n, 2);
  y.col(0) = x.array().sin().rowwise().sum();
  y.col(1) = x.col(0).cwiseProduct(x.col(d - 1));
  std::vector<std::string> names;
  for (Index k = 0; k < d; ++k) names.push_back(std::string("x").append(std::to_string(k)));
  FitOptions options;
  options.kernel = spec;
  options.method = method_from_name(method);
  options.inducing = 40;
  options.optimizer.name = "none";
  return std::make_shared<Model>(fit_gp(make_dataset(x, y, names, {"y0", "y1"}), options).model);
}

// Every buffer the calls need, made before the counters are armed.
struct Buffers {
  Buffers(const Predictor& predictor, MatrixXd points)
      : x(predictor.input_dim()),
        bad_x(predictor.input_dim()),
        mean(predictor.output_dim()),
        variance(predictor.output_dim()),
        too_long(predictor.output_dim() + 1),
        test_points(std::move(points)),
        bad_batch(test_points),
        batch_means(test_points.rows(), static_cast<Index>(predictor.output_dim())),
        batch_variances(test_points.rows(), static_cast<Index>(predictor.output_dim())) {
    bad_batch(0, 0) = std::numeric_limits<double>::quiet_NaN();
  }
  std::vector<double> x, bad_x, mean, variance, too_long;
  MatrixXd test_points, bad_batch, batch_means, batch_variances;
};

// Calls every predict form, successful and failing, `rounds` times; returns how many calls
// returned ok (so that the work cannot be optimised away and the paths are known to be taken).
long exercise(Predictor& predictor, Buffers& b, int rounds) {
  const std::size_t d = predictor.input_dim();
  const std::span<const double> xs(b.x);
  const std::span<double> mean(b.mean), variance(b.variance), too_long(b.too_long);
  long ok = 0;
  const auto tally = [&ok](PredictStatus s) { ok += s == PredictStatus::ok ? 1 : 0; };
  for (int r = 0; r < rounds; ++r) {
    for (Index i = 0; i < b.test_points.rows(); ++i) {
      for (std::size_t k = 0; k < d; ++k) b.x[k] = b.test_points(i, static_cast<Index>(k));
      tally(predictor.predict(b.x.data(), b.mean.data()));
      tally(predictor.predict(b.x.data(), b.mean.data(), b.variance.data()));
      tally(predictor.predict(xs, mean));
      tally(predictor.predict(xs, mean, variance));
      // Error paths.
      b.bad_x = b.x;
      b.bad_x[d - 1] = std::numeric_limits<double>::infinity();
      tally(predictor.predict(b.bad_x.data(), b.mean.data(), b.variance.data()));
      b.bad_x[0] = std::numeric_limits<double>::quiet_NaN();
      tally(predictor.predict(std::span<const double>(b.bad_x), mean));
      tally(predictor.predict(xs.first(d - 1), mean));
      tally(predictor.predict(xs, too_long));
      tally(predictor.predict(xs, mean, too_long));
      tally(predictor.predict(nullptr, b.mean.data()));
      tally(predictor.predict(b.x.data(), nullptr));
      // The prior variance, which needs no Cholesky factors: ok with every model.
      tally(predictor.prior_variance(b.x.data(), b.variance.data()));
      tally(predictor.prior_variance(xs, variance));
      tally(predictor.prior_variance(b.bad_x.data(), b.variance.data()));
      tally(predictor.prior_variance(xs, too_long));
      tally(predictor.prior_variance(nullptr, b.variance.data()));
    }
    // The batch form's error paths (its successful calls allocate work buffers).
    tally(predictor.predict_batch(b.bad_batch, b.batch_means));
    tally(predictor.predict_batch(b.bad_batch, b.batch_means, b.batch_variances));
    tally(predictor.predict_batch(b.test_points.leftCols(static_cast<Index>(d) - 1), b.batch_means));
  }
  return ok;
}

void expect_no_allocation(const std::shared_ptr<const Model>& model, VarianceKind kind, int rounds) {
  Predictor predictor(model, kind);
  Buffers buffers(predictor, 1.5 * random_normal(8, model->input_dim(), 99));
  exercise(predictor, buffers, 1);  // warm-up outside the window (first touch, lazy init)
  long ok = 0;
  const Counts c = count_allocations([&] { ok = exercise(predictor, buffers, rounds); });
  EXPECT_EQ(c.news, 0) << "operator new calls during " << rounds << " rounds of predictions";
  EXPECT_EQ(c.mallocs, 0) << "malloc-family calls during " << rounds << " rounds of predictions";
  // Per round and test point: 4 successful predictions with variances, 2 without, and 2 prior
  // variances.
  const bool v = model->has_variance();
  EXPECT_EQ(ok, rounds * buffers.test_points.rows() * ((v ? 4 : 2) + 2));
}

// ------------------------------------------------------------------ tests

TEST(PredictorAllocation, OperatorNewIsCounted) {
  const Counts c = count_allocations([] {
    void* p = ::operator new(24);
    escape(p);
    ::operator delete(p);
    auto* q = new (std::align_val_t{64}) double[3];
    escape(q);
    ::operator delete[](q, std::align_val_t{64});
  });
  EXPECT_EQ(c.news, 2);
}

TEST(PredictorAllocation, MallocIsCounted) {
#if !GPCOMP_TEST_COUNT_MALLOC
  GTEST_SKIP() << "malloc is not interposed here (AddressSanitizer, or not glibc)";
#else
  const Counts c = count_allocations([] {
    void* p = std::malloc(24);
    escape(p);
    std::free(p);
    VectorXd v(100);  // Eigen's dynamic storage goes through malloc, not operator new
    escape(v.data());
  });
  EXPECT_EQ(c.mallocs, 2);
  EXPECT_EQ(c.news, 0);
  // Allocations inside the runtime library (Eigen buffers of a Predictor) are seen too.
  const auto model = make_model(20, 2, {"se_ard"}, true);
  const Counts built = count_allocations([&] { Predictor predictor(model); });
  EXPECT_GT(built.mallocs, 0);
#endif
}

TEST(PredictorAllocation, SquaredExponentialArd) {
  const auto model = make_model(200, 5, {"se_ard"}, true);
  expect_no_allocation(model, VarianceKind::latent, 50);
  expect_no_allocation(model, VarianceKind::observation, 10);
}

TEST(PredictorAllocation, CompositeKernelsSeveralOutputs) {
  const auto model = make_model(120, 3, {"matern52_ard + linear", "(rq * matern32) + se", "se_ard * linear"}, true);
  expect_no_allocation(model, VarianceKind::latent, 30);
}

TEST(PredictorAllocation, EveryKernelSpec) {
  for (const char* spec : test_support::kKernelSpecs) {
    SCOPED_TRACE(spec);
    expect_no_allocation(make_model(40, 3, {spec}, true), VarianceKind::observation, 5);
  }
}

TEST(PredictorAllocation, SparseModels) {
  const auto vfe = make_sparse_model(300, 4, "matern52_ard + linear", "vfe");
  ASSERT_TRUE(vfe->sparse());
  expect_no_allocation(vfe, VarianceKind::latent, 20);
  expect_no_allocation(make_sparse_model(200, 3, "se_ard", "fitc"), VarianceKind::observation, 20);
}

TEST(PredictorAllocation, MeanOnlyModelAndNoVarianceStatus) {
  const auto model = make_model(150, 4, {"se_ard", "matern32_ard"}, false);
  expect_no_allocation(model, VarianceKind::latent, 30);
  Predictor predictor(model);
  const std::vector<double> x(4, 0.1);
  std::vector<double> mean(2), variance(2);
  const Counts c = count_allocations([&] {
    for (int i = 0; i < 100; ++i) {
      EXPECT_EQ(predictor.predict(x.data(), mean.data(), variance.data()), PredictStatus::no_variance);
    }
  });
  EXPECT_EQ(c.news + c.mallocs, 0);
}

// Explicit basis functions (exact and sod models): h(z), beta's mean and its covariance term.
std::shared_ptr<const Model> make_basis_model(Index n, Index d, const std::string& basis, bool with_variance,
                                              const std::string& method = "exact") {
  const MatrixXd x = random_normal(n, d, 23);
  MatrixXd y(n, 2);
  y.col(0) = 2.0 * x.col(0) + x.array().sin().rowwise().sum().matrix();
  y.col(1) = x.col(0).cwiseProduct(x.col(d - 1));
  std::vector<std::string> names;
  for (Index k = 0; k < d; ++k) names.push_back(std::string("x").append(std::to_string(k)));
  FitOptions options;
  options.method = method_from_name(method);
  if (method == "sod") options.inducing = n / 2;
  options.basis = parse_basis_family(basis);
  options.optimizer.name = "none";
  options.keep_variance = with_variance;
  return std::make_shared<Model>(fit_gp(make_dataset(x, y, names, {"y0", "y1"}), options).model);
}

TEST(PredictorAllocation, ExplicitBasisModels) {
  for (const char* basis : {"constant", "linear"}) {
    SCOPED_TRACE(basis);
    const auto model = make_basis_model(150, 4, basis, true);
    ASSERT_EQ(model->basis, parse_basis_family(basis));
    expect_no_allocation(model, VarianceKind::latent, 20);
    expect_no_allocation(model, VarianceKind::observation, 5);
    expect_no_allocation(make_basis_model(120, 3, basis, false), VarianceKind::latent, 10);
    expect_no_allocation(make_basis_model(200, 3, basis, true, "sod"), VarianceKind::latent, 10);
  }
}

// The rbd basis of a 6-joint arm (the UR5e URDF): the regressor's recursive Newton-Euler passes
// run inside predict(), in the Predictor's scratch.
std::shared_ptr<const Model> make_rbd_model(Index n, const std::string& share, bool with_variance) {
  const auto arm = gpcomp::dynamics::UrdfChainModel::from_file(std::string(GPCOMP_SOURCE_DIR) + "/datasets/urdf/ur5e.urdf");
  const Index joints = arm->dof();
  const MatrixXd x = random_normal(n, 3 * joints, 29);
  std::vector<std::string> names;
  for (const char* kind : {"q", "dq", "ddq"}) {
    for (Index j = 0; j < joints; ++j) names.push_back(std::string(kind) + std::to_string(j + 1));
  }
  const MatrixXd y = x.leftCols(2).array().sin().matrix();
  FitOptions options;
  options.basis = BasisFamily::rbd;
  options.rigid_body.chain = arm->rigid_body_chain();
  options.rigid_body.share = share == "none" ? RigidBodyBasisOptions::Share::none : RigidBodyBasisOptions::Share::outputs;
  options.optimizer.name = "none";
  options.keep_variance = with_variance;
  return std::make_shared<Model>(fit_gp(make_dataset(x, y, names, {"residual1", "residual2"}), options).model);
}

TEST(PredictorAllocation, RigidBodyBasisModels) {
  for (const char* share : {"outputs", "none"}) {
    SCOPED_TRACE(share);
    const auto model = make_rbd_model(120, share, true);
    ASSERT_EQ(model->basis, BasisFamily::rbd);
    ASSERT_GT(model->outputs[0].basis_mean.size(), 10);
    expect_no_allocation(model, VarianceKind::latent, 10);
    expect_no_allocation(model, VarianceKind::observation, 5);
    expect_no_allocation(make_rbd_model(80, share, false), VarianceKind::latent, 10);
  }
}

TEST(PredictorAllocation, BenchmarkSizedModel) {
  const auto model = make_model(1000, 21, {"se_ard"}, true);
  expect_no_allocation(model, VarianceKind::latent, 3);
}

TEST(PredictorAllocation, CApiPredict) {
  const auto model = make_model(80, 3, {"se_ard", "matern52_ard"}, true);
  const std::string path = testing::TempDir().append("gpcomp_allocation_c_api_model.json");
  save_model(*model, path);
  gpcomp_model* handle = gpcomp_model_load(path.c_str());
  ASSERT_NE(handle, nullptr) << gpcomp_last_error();
  const double x[3] = {0.2, -0.4, 1.1};
  const double bad[3] = {0.2, std::numeric_limits<double>::quiet_NaN(), 1.1};
  double mean[2] = {0, 0}, variance[2] = {0, 0};
  ASSERT_EQ(gpcomp_predict(handle, x, mean, variance), GPCOMP_OK);
  int ok = 0;
  const Counts c = count_allocations([&] {
    for (int i = 0; i < 500; ++i) {
      ok += gpcomp_predict(handle, x, mean, variance) == GPCOMP_OK;
      ok += gpcomp_predict(handle, x, mean, nullptr) == GPCOMP_OK;
      ok += gpcomp_predict(handle, bad, mean, variance) == GPCOMP_OK;
      ok += gpcomp_predict(nullptr, x, mean, variance) == GPCOMP_OK;
      escape(const_cast<char*>(gpcomp_status_message(GPCOMP_NON_FINITE_INPUT)));
    }
  });
  EXPECT_EQ(ok, 1000);
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  gpcomp_model_free(handle);
  std::remove(path.c_str());
}

// The error bound a controller evaluates per step (runtime/error_bound.hpp), from C++ and the C
// API: no allocation, and the C API's value is the C++ one.
TEST(PredictorAllocation, ErrorBoundPerStep) {
  auto bounded = std::make_shared<Model>(*make_model(80, 3, {"se_ard", "matern52_ard"}, true));
  bounded->error_bound.recorded = true;
  bounded->error_bound.confidence = 0.99;
  bounded->error_bound.variance = VarianceKind::observation;
  bounded->error_bound.beta = {2.5, 3.0};
  bounded->error_bound.offset = {0.01, 0.0};
  bounded->error_bound.domain_lower = Eigen::VectorXd::Constant(3, -1.2);
  bounded->error_bound.domain_upper = Eigen::VectorXd::Constant(3, 1.2);
  const std::string path = testing::TempDir().append("gpcomp_allocation_bound_model.json");
  save_model(*bounded, path);
  gpcomp_model* handle = gpcomp_model_load(path.c_str());
  ASSERT_NE(handle, nullptr) << gpcomp_last_error();
  Predictor predictor(bounded);
  const double x[3] = {0.2, -0.4, 1.1};
  double mean[2] = {0, 0}, variance[2] = {0, 0}, weight[2] = {1.0, 0.5}, delta = 0.0, sum = 0.0;
  ASSERT_EQ(predictor.predict(x, mean, variance), PredictStatus::ok);
  const double expected = compensation_error_bound(*bounded, mean, variance, weight);
  ASSERT_TRUE(std::isfinite(expected));
  const double outside[3] = {0.2, -1.4, 1.1};
  int ok = 0, covered = 0;
  const Counts c = count_allocations([&] {
    for (int i = 0; i < 500; ++i) {
      ok += predictor.predict(x, mean, variance) == PredictStatus::ok;
      covered += error_bound_covers(bounded->error_bound, x) ? 1 : 0;
      covered += error_bound_covers(bounded->error_bound, outside) ? 10 : 0;
      sum += compensation_error_bound(*bounded, mean, variance, weight);
      ok += gpcomp_error_bound(handle, mean, variance, weight, &delta) == GPCOMP_OK;
      ok += delta == expected;
    }
  });
  EXPECT_EQ(ok, 1500);
  EXPECT_EQ(covered, 500);  // x lies in the box [-1.2, 1.2]^3, `outside` does not (x2 = -1.4)
  EXPECT_NEAR(sum, 500 * expected, 1e-9 * std::abs(sum));
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  gpcomp_model_free(handle);
  std::remove(path.c_str());
}

// A sparse model file through the C API: the same numbers as the C++ Predictor, no allocation.
TEST(PredictorAllocation, CApiSparseModel) {
  const auto model = make_sparse_model(200, 3, "se_ard", "vfe");
  const std::string path = testing::TempDir().append("gpcomp_allocation_c_api_vfe.cbor");
  save_model(*model, path);
  gpcomp_model* handle = gpcomp_model_load(path.c_str());
  ASSERT_NE(handle, nullptr) << gpcomp_last_error();
  Predictor predictor(model);
  const double x[3] = {0.3, -0.2, 0.7};
  double mean[2] = {0, 0}, variance[2] = {0, 0}, expected_mean[2], expected_variance[2];
  ASSERT_EQ(predictor.predict(x, expected_mean, expected_variance), PredictStatus::ok);
  int ok = 0;
  const Counts c = count_allocations([&] {
    for (int i = 0; i < 200; ++i) ok += gpcomp_predict(handle, x, mean, variance) == GPCOMP_OK;
  });
  EXPECT_EQ(ok, 200);
  EXPECT_EQ(c.news + c.mallocs, 0);
  for (int o = 0; o < 2; ++o) {
    EXPECT_EQ(mean[o], expected_mean[o]);
    EXPECT_EQ(variance[o], expected_variance[o]);
  }
  gpcomp_model_free(handle);
  std::remove(path.c_str());
}


// OnlineGp: adds (appends, and removals once the window is full) and predictions, refused input
// included, allocate nothing, with and without explicit basis functions (rbd included), up to the
// default capacity of 500.
void expect_online_no_allocation(const std::shared_ptr<const Model>& model, Index capacity, AddTrigger::Kind trigger) {
  OnlineOptions options;
  options.capacity = capacity;
  options.forgetting = 0.999;
  options.trigger.kind = trigger;
  OnlineGp online(model, options);
  const Index d = model->input_dim(), m = model->output_dim();
  const MatrixXd xs = random_normal(400, d, 41), ys = random_normal(400, m, 43);
  VectorXd x(d), y(m), mean(m), variance(m);
  VectorXd bad = VectorXd::Zero(d);
  bad[0] = std::numeric_limits<double>::quiet_NaN();
  int results = 0;
  const Counts c = count_allocations([&] {
    for (Index i = 0; i < xs.rows(); ++i) {
      x = xs.row(i).transpose();
      y = ys.row(i).transpose();
      results += static_cast<int>(online.add(x.data(), y.data()));
      results += static_cast<int>(online.predict(x.data(), mean.data(), variance.data()));
      results += static_cast<int>(online.predict(x.data(), mean.data(), nullptr));
    }
    results += static_cast<int>(online.add(bad.data(), y.data()));
    results += static_cast<int>(online.predict(bad.data(), mean.data(), variance.data()));
  });
  escape(&results);
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  EXPECT_EQ(online.rejected(), 0u);
  if (!model->sparse()) {
    EXPECT_EQ(online.size(), std::min<Index>(capacity, model->training_rows() + static_cast<Index>(online.added())));
  }
  if (trigger == AddTrigger::Kind::always) {
    EXPECT_EQ(online.added(), 400u);
  }
}

TEST(OnlineGpAllocation, AddPredictRefactor) {
  const auto plain = make_model(60, 3, {"se_ard", "matern52_ard + linear"}, true);
  expect_online_no_allocation(plain, 40, AddTrigger::Kind::always);   // full from the start
  expect_online_no_allocation(plain, 200, AddTrigger::Kind::always);  // fills, then slides
  expect_online_no_allocation(plain, 100, AddTrigger::Kind::error_or_variance);
  expect_online_no_allocation(make_basis_model(80, 4, "linear", true), 50, AddTrigger::Kind::always);
  expect_online_no_allocation(make_rbd_model(120, "outputs", true), 100, AddTrigger::Kind::always);
  expect_online_no_allocation(make_model(600, 6, {"se_ard"}, true), 500, AddTrigger::Kind::always);
  expect_online_no_allocation(make_basis_model(600, 4, "linear", true), 500, AddTrigger::Kind::error_or_variance);
  // Sparse models: the rank-1 update of the statistics, with forgetting (0.999).
  for (const char* method : {"vfe", "fitc"}) {
    SCOPED_TRACE(method);
    const auto sparse = make_sparse_model(300, 4, "matern52_ard + linear", method);
    expect_online_no_allocation(sparse, 1, AddTrigger::Kind::always);
    expect_online_no_allocation(sparse, 1, AddTrigger::Kind::error_or_variance);
  }
}


// LocalGp: adds (appends, splits, and drops of the oldest once the pool is full) and predictions
// (blended across bands), refused input included, allocate nothing, with and without explicit
// basis functions (rbd included), for exact and sparse models.
void expect_local_no_allocation(const std::shared_ptr<const Model>& model, AddTrigger::Kind trigger) {
  LocalOptions options;
  options.expert_size = 20;
  options.max_points = 400;  // 20 experts: the training rows leave some to split during the counted adds
  options.overlap = 0.3;
  options.trigger.kind = trigger;
  LocalGp local(model, options);
  const Index d = model->input_dim(), m = model->output_dim();
  const MatrixXd xs = random_normal(600, d, 47), ys = random_normal(600, m, 49);
  VectorXd x(d), y(m), mean(m), variance(m);
  VectorXd bad = VectorXd::Zero(d);
  bad[0] = std::numeric_limits<double>::quiet_NaN();
  int results = 0;
  const std::uint64_t splits = local.splits(), dropped = local.dropped();
  const Counts c = count_allocations([&] {
    for (Index i = 0; i < xs.rows(); ++i) {
      x = xs.row(i).transpose();
      y = ys.row(i).transpose();
      results += static_cast<int>(local.add(x.data(), y.data()));
      results += static_cast<int>(local.predict(x.data(), mean.data(), variance.data()));
      results += static_cast<int>(local.predict(x.data(), mean.data(), nullptr));
    }
    results += static_cast<int>(local.add(bad.data(), y.data()));
    results += static_cast<int>(local.predict(bad.data(), mean.data(), variance.data()));
  });
  escape(&results);
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  if (trigger == AddTrigger::Kind::always) {
    EXPECT_GT(local.splits(), splits) << "the counted adds split experts";
    EXPECT_GT(local.dropped(), dropped) << "the counted adds dropped points";
  }
}

TEST(LocalGpAllocation, AddPredictSplitDrop) {
  const auto plain = make_model(60, 3, {"se_ard", "matern52_ard + linear"}, true);
  expect_local_no_allocation(plain, AddTrigger::Kind::always);
  expect_local_no_allocation(plain, AddTrigger::Kind::error_or_variance);
  expect_local_no_allocation(make_basis_model(80, 4, "linear", true), AddTrigger::Kind::always);
  expect_local_no_allocation(make_rbd_model(120, "outputs", true), AddTrigger::Kind::always);
  expect_local_no_allocation(make_sparse_model(300, 4, "matern52_ard + linear", "vfe"), AddTrigger::Kind::always);
}


// The swap test: a 1 kHz loop for 10 s (sleeping until each millisecond tick) that
// accepts published models, predicts, adds and offers every step, while a background thread
// refits every 2 s. The loop thread must allocate nothing; its worst and 99th percentile step
// times (excluding the sleep) are reported.
TEST(OnlineGpAllocation, ThousandHertzLoopWithRetrainingInTheBackground) {
  const auto model = make_model(150, 3, {"se_ard"}, true);
  RetrainingOptions options;
  options.period = 2.0;
  options.max_rows = 200;
  options.online.capacity = 200;
  options.fit.kernel = "se_ard";
  options.fit.restarts = 0;
  Retrainer retrainer(model, options);
  constexpr int steps = 10000;
  std::vector<double> step_seconds(steps, 0.0);  // preallocated: written by the loop
  VectorXd x(3), y(1), mean(1), variance(1);
  std::mt19937_64 rng(3);  // no allocation in use
  std::normal_distribution<double> normal;
  int accepted = 0, offered = 0;
  using clock = std::chrono::steady_clock;
  const Counts c = count_allocations([&] {
    auto tick = clock::now();
    // 10 s at least; a slow (sanitizer) build keeps going until three models were swapped in.
    for (int k = 0; k < steps || (accepted < 3 && k < 12 * steps); ++k) {
      tick += std::chrono::milliseconds(1);
      const auto begin = clock::now();
      accepted += retrainer.accept() ? 1 : 0;
      OnlineGp& online = retrainer.online();
      const double t = 1e-3 * k;
      x << std::sin(0.7 * t), std::cos(0.3 * t), 0.5 * std::sin(1.1 * t);
      // The plant changes at t = 5 s: the retrained models must follow it.
      y[0] = std::sin(x[0]) + x[1] * x[2] + (t >= 5.0 ? 0.5 : 0.0) + 0.01 * normal(rng);
      online.predict(x.data(), mean.data(), variance.data());
      online.add(x.data(), y.data());
      offered += retrainer.offer(x.data(), y.data()) ? 1 : 0;
      if (k < steps) step_seconds[static_cast<std::size_t>(k)] = std::chrono::duration<double>(clock::now() - begin).count();
      std::this_thread::sleep_until(tick);
    }
  });
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  EXPECT_EQ(c.frees, 0);  // the swapped-out models are freed by the background thread
  EXPECT_GE(offered, steps);
  EXPECT_EQ(retrainer.dropped(), 0u);
  EXPECT_GE(retrainer.published(), 3u) << retrainer.last_failure();
  EXPECT_GE(accepted, 3);
  EXPECT_EQ(static_cast<std::uint64_t>(accepted), retrainer.accepted());
  std::sort(step_seconds.begin(), step_seconds.end());
  const double p99 = step_seconds[steps * 99 / 100], worst = step_seconds.back();
  std::cout << "[ loop ] 1 kHz for 10 s, " << accepted << " models swapped in: step time p99 " << 1e6 * p99
            << " us, worst " << 1e6 * worst << " us\n";
  ::testing::Test::RecordProperty("step_p99_us", std::to_string(1e6 * p99));
  ::testing::Test::RecordProperty("step_worst_us", std::to_string(1e6 * worst));
}

TEST(OnlineGpAllocation, RetrainerRefusesBadOptions) {
  const auto model = make_model(50, 3, {"se_ard"}, true);
  RetrainingOptions options;
  options.online.capacity = 100;
  options.max_rows = 200;
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { Retrainer r(model, options); }, ErrorCode::usage), "capacity"));
  options.max_rows = 100;
  options.period = 0.0;
  EXPECT_TRUE(test_support::contains(
      test_support::error_message([&] { Retrainer r(model, options); }, ErrorCode::usage), "period"));
}


// The loop's C calls on an online handle (gpcomp_online, gpcomp_local).
template <class Handle>
struct LoopCalls {
  int (*accept)(Handle*);
  int (*add)(Handle*, const double*, const double*);
  int (*predict)(Handle*, const double*, double*, double*);
  long long (*size)(const Handle*);
  long long (*count)(const Handle*, int);
  int (*publish)(Handle*, const gpcomp_model*);
};

// add, predict, size, a count and accept (of a model published outside the counted window)
// allocate nothing and free nothing, over 300 random points of a two-output model.
template <class Handle>
void expect_c_loop_allocates_nothing(Handle* online, gpcomp_model* handle, const LoopCalls<Handle>& c, int count) {
  const MatrixXd xs = random_normal(300, 3, 51), ys = random_normal(300, 2, 53);
  double mean[2], variance[2];
  long long total = 0;
  std::vector<VectorXd> points, targets;  // built before counting
  for (Index i = 0; i < xs.rows(); ++i) {
    points.push_back(xs.row(i).transpose());
    targets.push_back(ys.row(i).transpose());
  }
  const Counts first = count_allocations([&] {
    for (std::size_t i = 0; i < points.size(); ++i) {
      total += c.accept(online);
      total += c.add(online, points[i].data(), targets[i].data());
      total += c.predict(online, points[i].data(), mean, variance);
      total += c.size(online) + c.count(online, count);
    }
  });
  ASSERT_EQ(c.publish(online, handle), 1) << gpcomp_last_error();
  int accepted = 0;
  const Counts second = count_allocations([&] {
    accepted = c.accept(online);
    for (std::size_t i = 0; i < points.size(); ++i) total += c.add(online, points[i].data(), targets[i].data());
  });
  escape(&total);
  EXPECT_EQ(accepted, 1);
  EXPECT_EQ(first.news + first.mallocs + first.frees, 0);
  EXPECT_EQ(second.news + second.mallocs + second.frees, 0);
}

// A two-output model's file, loaded through the C API.
gpcomp_model* load_c_model(const std::string& name) {
  const auto model = make_model(80, 3, {"se_ard", "matern52_ard"}, true);
  const std::string path = testing::TempDir().append(name);
  save_model(*model, path);
  gpcomp_model* handle = gpcomp_model_load(path.c_str());
  std::remove(path.c_str());
  return handle;
}

TEST(OnlineGpAllocation, CApi) {
  gpcomp_model* handle = load_c_model("gpcomp_allocation_online_model.json");
  ASSERT_NE(handle, nullptr) << gpcomp_last_error();
  gpcomp_online_options options;
  gpcomp_online_default_options(&options);
  options.capacity = 100;
  options.trigger = GPCOMP_TRIGGER_ERROR_OR_VARIANCE;
  gpcomp_online* online = gpcomp_online_create(handle, &options);
  ASSERT_NE(online, nullptr) << gpcomp_last_error();
  expect_c_loop_allocates_nothing(online, handle,
                                  {gpcomp_online_accept, gpcomp_online_add, gpcomp_online_predict, gpcomp_online_size,
                                   gpcomp_online_count, gpcomp_online_publish},
                                  GPCOMP_ADDED);
  gpcomp_online_free(online);
  gpcomp_model_free(handle);
}

TEST(LocalGpAllocation, CApi) {
  gpcomp_model* handle = load_c_model("gpcomp_allocation_local_model.json");
  ASSERT_NE(handle, nullptr) << gpcomp_last_error();
  gpcomp_local_options options;
  gpcomp_local_default_options(&options);
  options.expert_size = 30;
  options.max_points = 150;
  options.trigger = GPCOMP_TRIGGER_ERROR_OR_VARIANCE;
  gpcomp_local* local = gpcomp_local_create(handle, &options);
  ASSERT_NE(local, nullptr) << gpcomp_last_error();
  expect_c_loop_allocates_nothing(local, handle,
                                  {gpcomp_local_accept, gpcomp_local_add, gpcomp_local_predict, gpcomp_local_size,
                                   gpcomp_local_count, gpcomp_local_publish},
                                  GPCOMP_DROPPED);
  EXPECT_GT(gpcomp_local_count(local, GPCOMP_SPLITS), 0);
  gpcomp_local_free(local);
  gpcomp_model_free(handle);
}

}  // namespace
}  // namespace gpcomp::train
