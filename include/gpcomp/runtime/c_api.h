/* gpcomp runtime C API: load a frozen GP model file and predict from plain C (C99), Simulink
 * S-functions, MATLAB (loadlibrary/calllib) or Python (ctypes).
 *
 * A gpcomp_model handle is opaque. It owns the loaded model and one gpcomp::runtime::Predictor, i.e. all
 * scratch memory prediction needs; gpcomp_predict then allocates nothing, takes no lock, never
 * throws and runs in a time bounded by the model size. A handle must not be used by two threads
 * at once: load one handle per thread (or guard it). No C++ exception ever crosses this boundary.
 *
 * Prediction, for every output o at once (all quantities of the model file, model_io.hpp):
 *   z      = (x - input_mean) / input_scale
 *   mean_o = target_mean_o + target_scale_o * k_o(z, Z)^T alpha_o
 *   var_o  = target_scale_o^2 * max(0, k_o(z, z) - |L_o^-1 k_o(z, Z)|^2)     (latent f, no noise)
 *
 * Link with -lgpcomp_runtime (the shared library libgpcomp_runtime.so, or the static archive
 * plus the C++ standard library).
 */
#ifndef GPCOMP_RUNTIME_C_API_H
#define GPCOMP_RUNTIME_C_API_H

#include <stddef.h>

#ifdef __cplusplus
#define GPCOMP_C_NOEXCEPT noexcept
extern "C" {
#else
#define GPCOMP_C_NOEXCEPT
#endif

/* Opaque model handle. */
typedef struct gpcomp_model gpcomp_model;

/* Status codes of gpcomp_predict; 0..4 and 6 are the values of gpcomp::runtime::PredictStatus. */
enum {
  GPCOMP_OK = 0,
  GPCOMP_WRONG_INPUT_DIMENSION = 1, /* x (or mean) is NULL */
  GPCOMP_WRONG_OUTPUT_DIMENSION = 2,
  GPCOMP_NON_FINITE_INPUT = 3,      /* x holds NaN or Inf */
  GPCOMP_NO_VARIANCE = 4,           /* variance asked of a model saved without Cholesky factors */
  GPCOMP_NO_ERROR_BOUND = 5,        /* gpcomp_error_bound: no bound stored, or non-finite values */
  GPCOMP_OUT_OF_MEMORY = 6,         /* gpcomp_predict_batch: its work buffers could not be allocated */
  GPCOMP_INVALID_HANDLE = -1        /* model handle is NULL (C API only) */
};

/* Loads a model file (JSON, or CBOR when the path ends in ".cbor"), validating format, version,
 * checksum, shapes and finiteness. Returns a new handle, to be released with gpcomp_model_free,
 * or NULL on any failure (missing file, corrupt model, out of memory); gpcomp_last_error() then
 * tells why. path must be a NUL-terminated file name. */
gpcomp_model* gpcomp_model_load(const char* path) GPCOMP_C_NOEXCEPT;

/* Releases a handle and everything it owns; NULL is ignored. Names obtained from the handle become
 * invalid. */
void gpcomp_model_free(gpcomp_model* model) GPCOMP_C_NOEXCEPT;

/* Text of the last gpcomp_model_load failure in the calling thread (thread-local), or "" if none.
 * The pointer stays valid until the next gpcomp_model_load in this thread. Never NULL.
 * gpcomp_predict does not set it: it returns a status, see gpcomp_status_message. */
const char* gpcomp_last_error(void) GPCOMP_C_NOEXCEPT;

/* Short static English text for a gpcomp_predict status ("ok", "input contains NaN or Inf", ...). */
const char* gpcomp_status_message(int status) GPCOMP_C_NOEXCEPT;

/* Number of inputs d (length of x) and of outputs m (length of mean and variance); -1 for NULL. */
int gpcomp_input_dim(const gpcomp_model* model) GPCOMP_C_NOEXCEPT;
int gpcomp_output_dim(const gpcomp_model* model) GPCOMP_C_NOEXCEPT;

/* Name of input i (0 <= i < d) or output i (0 <= i < m) as stored in the model file, owned by the
 * handle (valid until gpcomp_model_free). NULL for a NULL handle or an index out of range. */
const char* gpcomp_input_name(const gpcomp_model* model, int i) GPCOMP_C_NOEXCEPT;
const char* gpcomp_output_name(const gpcomp_model* model, int i) GPCOMP_C_NOEXCEPT;

/* 1 if the model carries its Cholesky factors (variances available), 0 if not or NULL. */
int gpcomp_has_variance(const gpcomp_model* model) GPCOMP_C_NOEXCEPT;

/* Predicts at one input. x: d doubles in the units of the training data (raw, not standardised);
 * mean: room for m doubles; variance: room for m doubles, or NULL for the mean only (O(N d)
 * instead of O(N^2)). Returns GPCOMP_OK and writes mean (and variance); on any other status the
 * output buffers are left untouched. No allocation, no lock, no exception. */
int gpcomp_predict(gpcomp_model* model, const double* x, double* mean, double* variance) GPCOMP_C_NOEXCEPT;

/* Predicts at many inputs at once, for evaluation and offline use (not for a control loop: it
 * allocates). x: rows x d doubles, row after row (C order); mean: rows x m; variance: rows x m or
 * NULL. The rows go in blocks through one matrix product and one blocked triangular solve each,
 * on `threads` threads (0 or less: all hardware threads); the results agree with gpcomp_predict's to
 * 1e-12 relative to each output's scale (Predictor::predict_batch) and do not depend on the
 * thread count. Every row is checked first: a non-finite one returns GPCOMP_NON_FINITE_INPUT.
 * The outputs are written only on GPCOMP_OK; GPCOMP_OUT_OF_MEMORY if the work buffers could not
 * be allocated. Thread-safe as gpcomp_predict is: one call on a handle at a time. */
int gpcomp_predict_batch(gpcomp_model* model, const double* x, size_t rows, double* mean, double* variance,
                         int threads) GPCOMP_C_NOEXCEPT;

/* The torque error a controller is left with under the model's stored error bound
 * (gpcomp/runtime/error_bound.hpp; gp-eval --error-bound ... --model-out writes one):
 *   delta = | (beta_o sigma_o + offset_o + |1 - w_o| |mean_o|)_o |_2
 * from what gpcomp_predict (or gpcomp_online_predict with observation = 0) gave: mean and the
 * latent variance, m doubles each; weight: m doubles (the share of mean_o applied) or NULL for
 * full compensation. sigma_o is the bound's own (latent, or latent plus noise). Returns
 * GPCOMP_OK and writes *delta; GPCOMP_NO_ERROR_BOUND if the model stores none or the values are
 * not finite; GPCOMP_INVALID_HANDLE for NULL arguments. No allocation, no lock, no exception. */
int gpcomp_error_bound(const gpcomp_model* model, const double* mean, const double* variance, const double* weight,
                       double* delta) GPCOMP_C_NOEXCEPT;

/* ---------------------------------------------------------------- online learning
 *
 * An online GP (gpcomp/runtime/online_gp.hpp) starts from a loaded model and updates its
 * posterior with every add, at the model's hyperparameters: an exact or sod model keeps a window
 * of the latest `capacity` observations; a vfe or fitc model (without explicit basis functions)
 * updates its sparse statistics and ignores `capacity`. add and predict allocate nothing, take no lock and never throw.
 * A retrained model (from gp-fit on newer logs, in another thread or process) is handed over with
 * gpcomp_online_publish on a background thread and taken by the loop with gpcomp_online_accept
 * at the start of a step: an atomic pointer exchange (online_exchange.hpp). add, predict and
 * accept: the loop thread only; publish: one background thread at a time. */
typedef struct gpcomp_online gpcomp_online;

enum {
  GPCOMP_TRIGGER_ALWAYS = 0,
  GPCOMP_TRIGGER_ERROR = 1,             /* |y - mean| > kappa * sqrt(observation variance) */
  GPCOMP_TRIGGER_VARIANCE = 2,          /* latent variance > variance_ratio * prior variance */
  GPCOMP_TRIGGER_ERROR_OR_VARIANCE = 3
};

/* Results of gpcomp_online_add (the values of gpcomp::runtime::AddResult); GPCOMP_BASIS_FAILURES selects
 * a count of gpcomp_online_count only. */
enum { GPCOMP_ADDED = 0, GPCOMP_SKIPPED = 1, GPCOMP_REJECTED = 2, GPCOMP_BAD_INPUT = 3, GPCOMP_BASIS_FAILURES = 4 };

typedef struct gpcomp_online_options {
  int capacity;          /* C >= 1 */
  double forgetting;     /* in (0, 1]: per add, the prior information on the basis coefficients is scaled by it */
  int trigger;           /* GPCOMP_TRIGGER_* */
  double kappa;          /* error trigger */
  double variance_ratio; /* variance trigger */
  int observation;       /* 1: gpcomp_online_predict returns the variance of a new observation, 0: latent */
} gpcomp_online_options;

/* capacity 500, forgetting 1, trigger always, kappa 2, variance_ratio 0.5, latent variance. */
void gpcomp_online_default_options(gpcomp_online_options* options) GPCOMP_C_NOEXCEPT;

/* A new online GP from a loaded model (which the caller may free afterwards), or NULL with
 * gpcomp_last_error() telling why (no variances, a sparse model with a basis, bad options).
 * Allocates. */
gpcomp_online* gpcomp_online_create(const gpcomp_model* model, const gpcomp_online_options* options) GPCOMP_C_NOEXCEPT;
void gpcomp_online_free(gpcomp_online* online) GPCOMP_C_NOEXCEPT;

/* One observation: x (d raw inputs), y (m raw outputs). Returns GPCOMP_ADDED, GPCOMP_SKIPPED (the
 * trigger did not fire), GPCOMP_REJECTED (rounding broke the factor's definiteness: the window is
 * unchanged), GPCOMP_BAD_INPUT, or GPCOMP_INVALID_HANDLE. */
int gpcomp_online_add(gpcomp_online* online, const double* x, const double* y) GPCOMP_C_NOEXCEPT;
/* As gpcomp_predict, from the current window. */
int gpcomp_online_predict(gpcomp_online* online, const double* x, double* mean, double* variance) GPCOMP_C_NOEXCEPT;
/* Loop thread: points in the window now (0 for a sparse model); counts of GPCOMP_ADDED,
 * GPCOMP_SKIPPED or GPCOMP_REJECTED results, or of GPCOMP_BASIS_FAILURES (updates that kept the
 * last basis coefficients, or skipped a sparse model's forgetting), of the current model (they
 * restart with each accepted model); -1 for NULL or another selector. */
long long gpcomp_online_size(const gpcomp_online* online) GPCOMP_C_NOEXCEPT;
long long gpcomp_online_count(const gpcomp_online* online, int result) GPCOMP_C_NOEXCEPT;

/* Background thread: builds an online GP from `retrained` (same inputs and outputs, the options
 * of gpcomp_online_create) and publishes it. Returns 1 when published, 0 while the previous one
 * still waits to be accepted (call again later), -1 on failure (gpcomp_last_error()). Allocates. */
int gpcomp_online_publish(gpcomp_online* online, const gpcomp_model* retrained) GPCOMP_C_NOEXCEPT;
/* Loop thread, at the start of a step: 1 if a published model was swapped in, else 0 (-1 for NULL). */
int gpcomp_online_accept(gpcomp_online* online) GPCOMP_C_NOEXCEPT;
/* Either thread: the loop asks for a retrained model (e.g. when its own drift test fires); the
 * background side reads and clears the request with gpcomp_online_retrain_requested (1 or 0). */
void gpcomp_online_request_retrain(gpcomp_online* online) GPCOMP_C_NOEXCEPT;
int gpcomp_online_retrain_requested(gpcomp_online* online) GPCOMP_C_NOEXCEPT;

/* ---------------------------------------------------------------- local experts
 *
 * Local GP experts (gpcomp/runtime/local_gp.hpp): a tree of exact GPs of at most `expert_size`
 * points each, at a loaded model's hyperparameters, `max_points` in all, which keep what the robot
 * learned in the regions it left. The same loop rules as gpcomp_online: add, predict and accept
 * allocate nothing, take no lock and never throw; add, predict and accept: the loop thread only;
 * publish: one background thread at a time. */
typedef struct gpcomp_local gpcomp_local;

/* Counts of gpcomp_local_count beside GPCOMP_ADDED, GPCOMP_SKIPPED and GPCOMP_REJECTED. */
enum { GPCOMP_DROPPED = 5, GPCOMP_SPLITS = 6, GPCOMP_EXPERTS = 7 };

typedef struct gpcomp_local_options {
  long long expert_size;  /* N-bar >= 1 */
  long long max_points;   /* >= 1 */
  long long max_experts;  /* slots in the pool; 0: ceil(max_points / expert_size) */
  double overlap;         /* in [0, 1]: the overlap band's width as a share of a split's extent */
  int blend;              /* >= 1: the most experts one prediction blends */
  int precision_weights;  /* 1: weigh the route's weights by each expert's precision; 0: the route's alone */
  int trigger;            /* GPCOMP_TRIGGER_* */
  double kappa;           /* error trigger */
  double variance_ratio;  /* variance trigger */
  int observation;        /* 1: gpcomp_local_predict returns the variance of a new observation, 0: latent */
} gpcomp_local_options;

/* expert_size 100, max_points 10000, max_experts 0, overlap 0.1, blend 4, precision weights,
 * trigger always, kappa 2, variance_ratio 0.5, latent variance. */
void gpcomp_local_default_options(gpcomp_local_options* options) GPCOMP_C_NOEXCEPT;

/* New local experts from a loaded model (which the caller may free afterwards), starting from its
 * training rows, or NULL with gpcomp_last_error() telling why (bad options, a pool over 64 GiB, a
 * model fitted with correlated noise). Allocates the whole pool. */
gpcomp_local* gpcomp_local_create(const gpcomp_model* model, const gpcomp_local_options* options) GPCOMP_C_NOEXCEPT;
void gpcomp_local_free(gpcomp_local* local) GPCOMP_C_NOEXCEPT;

/* As gpcomp_online_add (GPCOMP_REJECTED: the new point's pivot lost definiteness to rounding). */
int gpcomp_local_add(gpcomp_local* local, const double* x, const double* y) GPCOMP_C_NOEXCEPT;
/* As gpcomp_predict, from the experts covering x. */
int gpcomp_local_predict(gpcomp_local* local, const double* x, double* mean, double* variance) GPCOMP_C_NOEXCEPT;
/* Loop thread: points kept now; counts of GPCOMP_ADDED, GPCOMP_SKIPPED, GPCOMP_REJECTED,
 * GPCOMP_DROPPED (points removed to make room) or GPCOMP_SPLITS, or the number of experts
 * (GPCOMP_EXPERTS), of the current model; -1 for NULL or another selector. */
long long gpcomp_local_size(const gpcomp_local* local) GPCOMP_C_NOEXCEPT;
long long gpcomp_local_count(const gpcomp_local* local, int which) GPCOMP_C_NOEXCEPT;

/* As gpcomp_online_publish and gpcomp_online_accept: new local experts from `retrained` (the
 * options of gpcomp_local_create), handed to the loop. */
int gpcomp_local_publish(gpcomp_local* local, const gpcomp_model* retrained) GPCOMP_C_NOEXCEPT;
int gpcomp_local_accept(gpcomp_local* local) GPCOMP_C_NOEXCEPT;

#ifdef __cplusplus
}
#endif

#endif /* GPCOMP_RUNTIME_C_API_H */
