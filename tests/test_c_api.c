/* The C API used from C (this file is compiled as C99): load the fixture model, check dimensions
 * and names, predict means and variances, check the status codes of bad calls (and that they
 * leave the outputs untouched), and NULL plus error text for a missing and a corrupt file.
 *
 * Usage: test_c_api MODEL_FILE [SCRATCH_FILE]
 * MODEL_FILE is tests/data/c_api_model.json, fitted on 40 rows of
 *   tau_a = sin(q) + 0.3 dq,   tau_b = 0.5 q dq - 0.2 u   (+ 0.01 noise)
 * with q in [-1.5, 1.5], dq in [-2, 2], u in [-3, 3]. Regenerate it with
 *   build/tools/bench/bench_predict --write-fixture=tests/data/c_api_model.json
 * SCRATCH_FILE (default "c_api_corrupt_model.json" in the working directory) is overwritten with
 * a corrupt model and removed again.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gpcomp/runtime/c_api.h"

static int failures = 0;

#define CHECK(condition)                                                   \
  do {                                                                     \
    if (!(condition)) {                                                    \
      fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #condition); \
      ++failures;                                                          \
    }                                                                      \
  } while (0)

static double tau_a(const double* x) { return sin(x[0]) + 0.3 * x[1]; }
static double tau_b(const double* x) { return 0.5 * x[0] * x[1] - 0.2 * x[2]; }

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

static void check_model(gpcomp_model* model) {
  const double sentinel = -777.25;
  const double inside[3] = {0.3, -0.5, 1.0};
  const double far_away[3] = {40.0, 30.0, -90.0};
  double x_bad[3] = {0.3, -0.5, 1.0};
  double mean[2], variance[2], mean_only[2], far_mean[2], far_variance[2];
  int i;

  CHECK(gpcomp_input_dim(model) == 3);
  CHECK(gpcomp_output_dim(model) == 2);
  CHECK(gpcomp_has_variance(model) == 1);
  CHECK(gpcomp_input_name(model, 0) != NULL && strcmp(gpcomp_input_name(model, 0), "q") == 0);
  CHECK(gpcomp_input_name(model, 1) != NULL && strcmp(gpcomp_input_name(model, 1), "dq") == 0);
  CHECK(gpcomp_input_name(model, 2) != NULL && strcmp(gpcomp_input_name(model, 2), "u") == 0);
  CHECK(gpcomp_output_name(model, 0) != NULL && strcmp(gpcomp_output_name(model, 0), "tau_a") == 0);
  CHECK(gpcomp_output_name(model, 1) != NULL && strcmp(gpcomp_output_name(model, 1), "tau_b") == 0);
  CHECK(gpcomp_input_name(model, 3) == NULL);
  CHECK(gpcomp_input_name(model, -1) == NULL);
  CHECK(gpcomp_output_name(model, 2) == NULL);

  /* Inside the training region the GP reproduces the function; its variance is small. */
  CHECK(gpcomp_predict(model, inside, mean, variance) == GPCOMP_OK);
  printf("x = (%g, %g, %g): tau_a %.6f (true %.6f, var %.3g), tau_b %.6f (true %.6f, var %.3g)\n",
         inside[0], inside[1], inside[2], mean[0], tau_a(inside), variance[0], mean[1], tau_b(inside),
         variance[1]);
  CHECK(fabs(mean[0] - tau_a(inside)) < 0.05);
  CHECK(fabs(mean[1] - tau_b(inside)) < 0.05);
  for (i = 0; i < 2; ++i) CHECK(variance[i] >= 0.0 && variance[i] < 1e-2);

  /* The mean does not depend on whether the variance is asked for. */
  CHECK(gpcomp_predict(model, inside, mean_only, NULL) == GPCOMP_OK);
  for (i = 0; i < 2; ++i) CHECK(same_bits(mean_only[i], mean[i]));

  /* Far from the data the variance grows towards the prior. */
  CHECK(gpcomp_predict(model, far_away, far_mean, far_variance) == GPCOMP_OK);
  for (i = 0; i < 2; ++i) CHECK(far_variance[i] > 10.0 * variance[i] && isfinite(far_mean[i]));

  /* Both points in one batch call (C order): gpcomp_predict's means bit for bit, its variances
   * within 1e-12 of the prior variance (here bounded by the far point's). */
  {
    double xs[6], batch_mean[4], batch_variance[4];
    for (i = 0; i < 3; ++i) {
      xs[i] = inside[i];
      xs[3 + i] = far_away[i];
    }
    CHECK(gpcomp_predict_batch(model, xs, 2, batch_mean, batch_variance, 0) == GPCOMP_OK);
    for (i = 0; i < 2; ++i) {
      CHECK(same_bits(batch_mean[i], mean[i]) && same_bits(batch_mean[2 + i], far_mean[i]));
      CHECK(fabs(batch_variance[i] - variance[i]) <= 1e-12 * far_variance[i]);
      CHECK(fabs(batch_variance[2 + i] - far_variance[i]) <= 1e-12 * far_variance[i]);
    }
  }

  /* Bad calls: a status, and the outputs untouched. */
  mean[0] = mean[1] = variance[0] = variance[1] = sentinel;
  x_bad[1] = NAN;
  CHECK(gpcomp_predict(model, x_bad, mean, variance) == GPCOMP_NON_FINITE_INPUT);
  x_bad[1] = INFINITY;
  CHECK(gpcomp_predict(model, x_bad, mean, NULL) == GPCOMP_NON_FINITE_INPUT);
  CHECK(gpcomp_predict(model, NULL, mean, variance) == GPCOMP_WRONG_INPUT_DIMENSION);
  CHECK(gpcomp_predict(model, inside, NULL, variance) == GPCOMP_WRONG_INPUT_DIMENSION);
  CHECK(gpcomp_predict(NULL, inside, mean, variance) == GPCOMP_INVALID_HANDLE);
  for (i = 0; i < 2; ++i) CHECK(mean[i] == sentinel && variance[i] == sentinel);

  CHECK(strcmp(gpcomp_status_message(GPCOMP_OK), "ok") == 0);
  CHECK(strstr(gpcomp_status_message(GPCOMP_NON_FINITE_INPUT), "NaN") != NULL);
  CHECK(strlen(gpcomp_status_message(GPCOMP_INVALID_HANDLE)) > 0);
  CHECK(strcmp(gpcomp_status_message(12345), "unknown status") == 0);
  CHECK(strcmp(gpcomp_status_message(7), "unknown status") == 0);
  CHECK(strcmp(gpcomp_status_message(-2), "unknown status") == 0);
}

/* The online GP from C: it starts as the loaded model, learns a shifted function (its mean moves
 * towards the new targets where they were added), refuses bad calls, and swaps in a published
 * model on accept. */
static void check_online(gpcomp_model* model) {
  gpcomp_online_options options;
  gpcomp_online* online;
  const double x[3] = {0.3, -0.5, 1.0};
  double point[3], y[2], mean[2], variance[2], frozen_mean[2], frozen_variance[2];
  int i, k;

  gpcomp_online_default_options(&options);
  CHECK(options.capacity == 500 && options.forgetting == 1.0 && options.trigger == GPCOMP_TRIGGER_ALWAYS);
  options.capacity = 60;
  online = gpcomp_online_create(model, &options);
  CHECK(online != NULL);
  if (online == NULL) {
    fprintf(stderr, "gpcomp_online_create: %s\n", gpcomp_last_error());
    return;
  }
  CHECK(gpcomp_online_size(online) == 40); /* the fixture's 40 training rows */
  CHECK(gpcomp_online_predict(online, x, mean, variance) == GPCOMP_OK);
  CHECK(gpcomp_predict(model, x, frozen_mean, frozen_variance) == GPCOMP_OK);
  for (k = 0; k < 2; ++k) {
    CHECK(fabs(mean[k] - frozen_mean[k]) < 1e-9 * (1.0 + fabs(frozen_mean[k])));
    CHECK(fabs(variance[k] - frozen_variance[k]) < 1e-9 * (1e-3 + frozen_variance[k]));
  }
  /* 100 observations of tau + 1 near x: the window slides (60 points), the mean follows. */
  for (i = 0; i < 100; ++i) {
    point[0] = x[0] + 0.01 * (i % 7);
    point[1] = x[1] - 0.01 * (i % 5);
    point[2] = x[2];
    y[0] = tau_a(point) + 1.0;
    y[1] = tau_b(point) + 1.0;
    CHECK(gpcomp_online_add(online, point, y) == GPCOMP_ADDED);
  }
  CHECK(gpcomp_online_size(online) == 60);
  CHECK(gpcomp_online_count(online, GPCOMP_ADDED) == 100);
  CHECK(gpcomp_online_count(online, GPCOMP_SKIPPED) == 0);
  CHECK(gpcomp_online_count(online, GPCOMP_BASIS_FAILURES) == 0);
  CHECK(gpcomp_online_count(online, 9) == -1);
  CHECK(gpcomp_online_predict(online, x, mean, variance) == GPCOMP_OK);
  CHECK(fabs(mean[0] - (tau_a(x) + 1.0)) < 0.05);
  CHECK(fabs(mean[1] - (tau_b(x) + 1.0)) < 0.05);
  point[1] = NAN;
  CHECK(gpcomp_online_add(online, point, y) == GPCOMP_BAD_INPUT);
  CHECK(gpcomp_online_predict(online, point, mean, variance) == GPCOMP_NON_FINITE_INPUT);
  CHECK(gpcomp_online_add(NULL, x, y) == GPCOMP_INVALID_HANDLE);
  CHECK(gpcomp_online_size(NULL) == -1);

  /* A published model waits for accept; a second publish is refused until then. */
  CHECK(gpcomp_online_accept(online) == 0);
  CHECK(gpcomp_online_publish(online, model) == 1);
  CHECK(gpcomp_online_publish(online, model) == 0);
  CHECK(gpcomp_online_accept(online) == 1);
  CHECK(gpcomp_online_accept(online) == 0);
  CHECK(gpcomp_online_size(online) == 40); /* the published model's window */
  CHECK(gpcomp_online_count(online, GPCOMP_ADDED) == 0);
  CHECK(gpcomp_online_predict(online, x, mean, variance) == GPCOMP_OK);
  CHECK(fabs(mean[0] - frozen_mean[0]) < 1e-9 * (1.0 + fabs(frozen_mean[0])));
  CHECK(gpcomp_online_retrain_requested(online) == 0);
  gpcomp_online_request_retrain(online);
  CHECK(gpcomp_online_retrain_requested(online) == 1);
  CHECK(gpcomp_online_retrain_requested(online) == 0);
  CHECK(gpcomp_online_publish(online, NULL) == -1);
  gpcomp_online_free(online);
  gpcomp_online_free(NULL);

  options.capacity = 0;
  CHECK(gpcomp_online_create(model, &options) == NULL);
  printf("online, capacity 0: %s\n", gpcomp_last_error());
  CHECK(strstr(gpcomp_last_error(), "capacity") != NULL);
  options.capacity = 10;
  options.trigger = 7;
  CHECK(gpcomp_online_create(model, &options) == NULL);
  CHECK(gpcomp_online_create(NULL, &options) == NULL);
}

/* The local experts from C: they start as the loaded model in one expert, split as points
 * arrive, learn a shifted function where it was added, refuse bad calls, and swap in a
 * published model on accept. */
static void check_local(gpcomp_model* model) {
  gpcomp_local_options options;
  gpcomp_local* local;
  const double x[3] = {0.3, -0.5, 1.0};
  double point[3], y[2], mean[2], variance[2], frozen_mean[2], frozen_variance[2];
  int i, k;

  gpcomp_local_default_options(&options);
  CHECK(options.expert_size == 100 && options.max_points == 10000 && options.max_experts == 0);
  CHECK(options.overlap == 0.1 && options.blend == 4 && options.precision_weights == 1);
  CHECK(options.trigger == GPCOMP_TRIGGER_ALWAYS && options.observation == 0);
  options.expert_size = 40;
  options.max_points = 120;
  local = gpcomp_local_create(model, &options);
  CHECK(local != NULL);
  if (local == NULL) {
    fprintf(stderr, "gpcomp_local_create: %s\n", gpcomp_last_error());
    return;
  }
  CHECK(gpcomp_local_size(local) == 40); /* the fixture's 40 training rows, one full expert */
  CHECK(gpcomp_local_count(local, GPCOMP_EXPERTS) == 1);
  CHECK(gpcomp_local_predict(local, x, mean, variance) == GPCOMP_OK);
  CHECK(gpcomp_predict(model, x, frozen_mean, frozen_variance) == GPCOMP_OK);
  for (k = 0; k < 2; ++k) {
    CHECK(fabs(mean[k] - frozen_mean[k]) < 1e-9 * (1.0 + fabs(frozen_mean[k])));
    CHECK(fabs(variance[k] - frozen_variance[k]) < 1e-9 * (1e-3 + frozen_variance[k]));
  }
  for (i = 0; i < 200; ++i) {
    point[0] = x[0] + 0.01 * (i % 7);
    point[1] = x[1] - 0.01 * (i % 5);
    point[2] = x[2] + 0.002 * (i % 3);
    y[0] = tau_a(point) + 1.0;
    y[1] = tau_b(point) + 1.0;
    CHECK(gpcomp_local_add(local, point, y) == GPCOMP_ADDED);
  }
  CHECK(gpcomp_local_size(local) <= 120 && gpcomp_local_size(local) > 40);
  CHECK(gpcomp_local_count(local, GPCOMP_ADDED) == 240);
  CHECK(gpcomp_local_count(local, GPCOMP_DROPPED) == 240 - gpcomp_local_size(local));
  CHECK(gpcomp_local_count(local, GPCOMP_SPLITS) == 2);
  CHECK(gpcomp_local_count(local, GPCOMP_EXPERTS) == 3);
  CHECK(gpcomp_local_count(local, 9) == -1);
  CHECK(gpcomp_local_predict(local, x, mean, variance) == GPCOMP_OK);
  CHECK(fabs(mean[0] - (tau_a(x) + 1.0)) < 0.05);
  CHECK(fabs(mean[1] - (tau_b(x) + 1.0)) < 0.05);
  point[1] = NAN;
  CHECK(gpcomp_local_add(local, point, y) == GPCOMP_BAD_INPUT);
  CHECK(gpcomp_local_predict(local, point, mean, variance) == GPCOMP_NON_FINITE_INPUT);
  CHECK(gpcomp_local_add(NULL, x, y) == GPCOMP_INVALID_HANDLE);
  CHECK(gpcomp_local_size(NULL) == -1);

  CHECK(gpcomp_local_accept(local) == 0);
  CHECK(gpcomp_local_publish(local, model) == 1);
  CHECK(gpcomp_local_publish(local, model) == 0);
  CHECK(gpcomp_local_accept(local) == 1);
  CHECK(gpcomp_local_size(local) == 40);
  CHECK(gpcomp_local_count(local, GPCOMP_ADDED) == 40);
  CHECK(gpcomp_local_publish(local, NULL) == -1);
  gpcomp_local_free(local);
  gpcomp_local_free(NULL);

  options.expert_size = 0;
  CHECK(gpcomp_local_create(model, &options) == NULL);
  printf("local, expert_size 0: %s\n", gpcomp_last_error());
  CHECK(strstr(gpcomp_last_error(), "expert_size") != NULL);
  options.expert_size = 10;
  options.trigger = 7;
  CHECK(gpcomp_local_create(model, &options) == NULL);
  CHECK(strstr(gpcomp_last_error(), "trigger") != NULL);
  CHECK(gpcomp_local_create(NULL, &options) == NULL);
}

int main(int argc, char** argv) {
  const char* scratch = argc > 2 ? argv[2] : "c_api_corrupt_model.json";
  const char* missing = "/nonexistent-directory/no-such-model.json";
  gpcomp_model* model;
  FILE* file;

  if (argc < 2) {
    fprintf(stderr, "usage: %s MODEL_FILE [SCRATCH_FILE]\n", argv[0]);
    return 2;
  }
  model = gpcomp_model_load(argv[1]);
  if (model == NULL) {
    fprintf(stderr, "cannot load %s: %s\n", argv[1], gpcomp_last_error());
    return 1;
  }
  CHECK(strcmp(gpcomp_last_error(), "") == 0);
  check_model(model);
  check_online(model);
  check_local(model);
  {
    /* This model stores no error bound. */
    double mean[8] = {0}, variance[8] = {0}, delta = -1.0;
    CHECK(gpcomp_error_bound(model, mean, variance, NULL, &delta) == GPCOMP_NO_ERROR_BOUND && delta == -1.0);
    CHECK(gpcomp_error_bound(NULL, mean, variance, NULL, &delta) == GPCOMP_INVALID_HANDLE);
    CHECK(gpcomp_error_bound(model, mean, variance, NULL, NULL) == GPCOMP_INVALID_HANDLE);
    CHECK(strlen(gpcomp_status_message(GPCOMP_NO_ERROR_BOUND)) > 0);
  }
  gpcomp_model_free(model);
  gpcomp_model_free(NULL); /* ignored */

  /* NULL handles are answered, not dereferenced. */
  CHECK(gpcomp_input_dim(NULL) == -1 && gpcomp_output_dim(NULL) == -1);
  CHECK(gpcomp_input_name(NULL, 0) == NULL && gpcomp_output_name(NULL, 0) == NULL);
  CHECK(gpcomp_has_variance(NULL) == 0);

  /* A missing file: NULL, and the error text names the file. */
  CHECK(gpcomp_model_load(missing) == NULL);
  printf("missing file: %s\n", gpcomp_last_error());
  CHECK(strstr(gpcomp_last_error(), missing) != NULL);

  /* A corrupt file. */
  file = fopen(scratch, "w");
  CHECK(file != NULL);
  if (file != NULL) {
    fputs("{\"format\": \"gpcomp-model\", \"version\": 1, \"inputs\": [", file);
    fclose(file);
    CHECK(gpcomp_model_load(scratch) == NULL);
    printf("corrupt file: %s\n", gpcomp_last_error());
    CHECK(strlen(gpcomp_last_error()) > 0);
    remove(scratch);
  }
  CHECK(gpcomp_model_load(NULL) == NULL && strlen(gpcomp_last_error()) > 0);

  /* A successful load clears the error text. */
  model = gpcomp_model_load(argv[1]);
  CHECK(model != NULL && strcmp(gpcomp_last_error(), "") == 0);
  gpcomp_model_free(model);

  if (failures != 0) {
    fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  printf("all C API checks passed\n");
  return 0;
}
