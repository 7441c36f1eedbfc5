// Tests of the bounded minimiser (gpcomp/train/optimizer.hpp) on functions whose minimum is known:
// every gradient backend reaches it, a stop is called converged only where the projected
// gradient is small, a start that stops early resumes, and a stop that no resume can improve is
// told apart from convergence.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/optimizer.hpp"

namespace {

using gpcomp::train::minimize;
using gpcomp::train::ObjectiveFunction;
using gpcomp::train::OptimizationResult;
using gpcomp::train::OptimizerSettings;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Dynamic-size: GCC 12 warns falsely (-Warray-bounds) when AVX code copies an Eigen::Vector2d.
Eigen::VectorXd vector2(double a, double b) {
  Eigen::VectorXd v(2);
  v << a, b;
  return v;
}

// The Rosenbrock valley in n dimensions: minimum 0 at (1, ..., 1), badly scaled.
bool rosenbrock(const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
  value = 0.0;
  if (gradient != nullptr) gradient->setZero(x.size());
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i) {
    const double a = x[i + 1] - x[i] * x[i], b = 1.0 - x[i];
    value += 100.0 * a * a + b * b;
    if (gradient != nullptr) {
      (*gradient)[i] += -400.0 * a * x[i] - 2.0 * b;
      (*gradient)[i + 1] += 200.0 * a;
    }
  }
  return true;
}

// Rosenbrock + 1: NLopt's relative function tolerance cannot act at a minimum of 0.
OptimizationResult minimise_rosenbrock(const std::string& name, double relative_function_tolerance) {
  const ObjectiveFunction lifted = [](const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
    rosenbrock(x, value, gradient);
    value += 1.0;
    return true;
  };
  OptimizerSettings settings;
  settings.name = name;
  settings.relative_function_tolerance = relative_function_tolerance;
  settings.max_iterations = 5000;
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(6, -1.2);
  return minimize(lifted, x0, Eigen::VectorXd::Constant(6, -5.0), Eigen::VectorXd::Constant(6, 5.0), settings);
}

// f = 1 + (x - c)' A (x - c) / 2 with A = Q diag(1 .. 100) Q', minimum 1 at c (not 0: NLopt's
// relative function tolerance cannot act at 0).
bool coupled_quadratic(const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
  static const Eigen::MatrixXd a = [] {
    Eigen::MatrixXd q(4, 4);
    q << 1, 1, 1, 1, 1, -1, 1, -1, 1, 1, -1, -1, 1, -1, -1, 1;
    q *= 0.5;  // orthogonal
    return Eigen::MatrixXd(q * Eigen::Vector4d(1.0, 10.0, 40.0, 100.0).asDiagonal() * q.transpose());
  }();
  const Eigen::VectorXd d = x - Eigen::Vector4d(0.5, -1.0, 2.0, 0.25);
  value = 1.0 + 0.5 * d.dot(a * d);
  if (gradient != nullptr) *gradient = a * d;
  return true;
}

class GradientBackend : public ::testing::TestWithParam<std::string> {};

TEST_P(GradientBackend, ReachesTheMinimumOfACoupledQuadratic) {
  OptimizerSettings settings;
  settings.name = GetParam();
  const OptimizationResult r = minimize(coupled_quadratic, Eigen::Vector4d(3.0, 3.0, -3.0, 3.0),
                                        Eigen::VectorXd::Constant(4, -5.0), Eigen::VectorXd::Constant(4, 5.0), settings);
  ASSERT_TRUE(r.ok);
  EXPECT_LT(r.value - 1.0, 1e-9) << r.stop_reason;
  EXPECT_LT((r.x - Eigen::Vector4d(0.5, -1.0, 2.0, 0.25)).lpNorm<Eigen::Infinity>(), 1e-4) << r.stop_reason;
  EXPECT_TRUE(r.stop_reason.rfind("converged", 0) == 0) << r.stop_reason;
}

INSTANTIATE_TEST_SUITE_P(Optimizer, GradientBackend,
                         ::testing::Values("nlopt:lbfgs", "nlopt:slsqp", "nlopt:mma", "nlopt:tnewton", "ceres:lbfgs", "ceres:bfgs"));

TEST(Optimizer, LbfgsReachesTheRosenbrockMinimumAndGivesTheProjectedGradient) {
  const OptimizationResult r = minimise_rosenbrock("nlopt:lbfgs", 1e-10);
  EXPECT_LT(r.value - 1.0, 1e-8) << r.stop_reason;
  EXPECT_TRUE(r.stop_reason.rfind("converged", 0) == 0) << r.stop_reason;
  EXPECT_TRUE(contains(r.stop_reason, "projected gradient max")) << r.stop_reason;
}

class EveryStopIsChecked : public ::testing::TestWithParam<const char*> {};

TEST_P(EveryStopIsChecked, AStartThatStopsFarFromTheMinimumResumes) {
  // Rosenbrock + 1000 with a relative function tolerance of 1e-5: L-BFGS stops after two steps
  // that gain less than 1e-2, in the valley far from (1, ..., 1). The projected gradient there is
  // large, so the start resumes from its best point, with a tighter tolerance, until the
  // gradient is small.
  const ObjectiveFunction lifted = [](const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
    rosenbrock(x, value, gradient);
    value += 1000.0;
    return true;
  };
  OptimizerSettings settings;
  settings.name = GetParam();
  settings.relative_function_tolerance = 1e-5;
  settings.gradient_tolerance = 1e-6;
  settings.max_iterations = 5000;
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(6, -1.2);
  const OptimizationResult r =
      minimize(lifted, x0, Eigen::VectorXd::Constant(6, -5.0), Eigen::VectorXd::Constant(6, 5.0), settings);
  EXPECT_TRUE(contains(r.stop_reason, "resume")) << r.stop_reason;
  EXPECT_TRUE(r.stop_reason.rfind("converged", 0) == 0) << r.stop_reason;
  Eigen::VectorXd g(6);
  double value = 0.0;
  rosenbrock(r.x, value, &g);
  EXPECT_LE(g.lpNorm<Eigen::Infinity>(), 1e-6 * 1000.0) << r.stop_reason;
  EXPECT_LT((r.x - Eigen::VectorXd::Ones(6)).lpNorm<Eigen::Infinity>(), 1e-3) << r.stop_reason;
}

TEST_P(EveryStopIsChecked, AMinimumOnABoundIsStationary) {
  // f = (x0 + 2)^2 + (x1 - 0.5)^2 on [0, 1]^2: the minimum (0, 0.5) has df/dx0 = 4 > 0 pushing
  // out through the lower bound, which the projected gradient step counts by x0's distance to
  // it (NLopt lands on the bound; the Ceres sigmoid approaches it).
  const ObjectiveFunction f = [](const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
    value = (x[0] + 2.0) * (x[0] + 2.0) + (x[1] - 0.5) * (x[1] - 0.5);
    if (gradient != nullptr) *gradient = vector2(2.0 * (x[0] + 2.0), 2.0 * (x[1] - 0.5));
    return true;
  };
  OptimizerSettings settings;
  settings.name = GetParam();
  const OptimizationResult r = minimize(f, vector2(0.7, 0.9), vector2(0.0, 0.0), vector2(1.0, 1.0), settings);
  EXPECT_NEAR(r.x[0], 0.0, 1e-8);
  EXPECT_NEAR(r.x[1], 0.5, 1e-6);
  EXPECT_TRUE(r.stop_reason.rfind("converged", 0) == 0) << r.stop_reason;
}

TEST_P(EveryStopIsChecked, AKinkThatNoResumeCanPassIsNotCalledConverged) {
  // f = |x0 - 0.3| + (x1 - 0.2)^2: at the minimum the gradient jumps between -1 and +1, so the
  // best point's gradient never becomes small and a resume from it cannot do better.
  const ObjectiveFunction f = [](const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
    value = std::abs(x[0] - 0.3) + (x[1] - 0.2) * (x[1] - 0.2);
    if (gradient != nullptr) *gradient = vector2(x[0] >= 0.3 ? 1.0 : -1.0, 2.0 * (x[1] - 0.2));
    return true;
  };
  OptimizerSettings settings;
  settings.name = GetParam();
  const OptimizationResult r =
      minimize(f, vector2(-0.9, 0.9), vector2(-1.0, -1.0), vector2(1.0, 1.0), settings);
  EXPECT_NEAR(r.x[0], 0.3, 1e-3);
  EXPECT_TRUE(r.stop_reason.rfind("stopped", 0) == 0) << r.stop_reason;
  EXPECT_TRUE(contains(r.stop_reason, "above the tolerance")) << r.stop_reason;
}

TEST_P(EveryStopIsChecked, TheBudgetHoldsAcrossResumes) {
  // max_iterations bounds a start, resumes included: NLopt's evaluations, Ceres's iterations.
  OptimizerSettings settings;
  settings.name = GetParam();
  settings.relative_function_tolerance = 1e-2;
  settings.max_iterations = 30;
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(6, -1.2);
  const OptimizationResult r =
      minimize(rosenbrock, x0, Eigen::VectorXd::Constant(6, -5.0), Eigen::VectorXd::Constant(6, 5.0), settings);
  EXPECT_LE(settings.name.rfind("nlopt:", 0) == 0 ? r.evaluations : r.iterations, 30);
  EXPECT_TRUE(r.hit_iteration_limit || r.stop_reason.rfind("converged", 0) == 0) << r.stop_reason;
}

// Many minima: sum_i 2 - cos(3 x_i) + 0.05 (x_i - 2)^2, so that backends taking different
// paths from one start end in different ones.
bool wells(const Eigen::VectorXd& x, double& value, Eigen::VectorXd* gradient) {
  value = 0.0;
  if (gradient != nullptr) gradient->resize(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    value += 2.0 - std::cos(3.0 * x[i]) + 0.05 * (x[i] - 2.0) * (x[i] - 2.0);
    if (gradient != nullptr) (*gradient)[i] = 3.0 * std::sin(3.0 * x[i]) + 0.1 * (x[i] - 2.0);
  }
  return true;
}

// auto runs nlopt:lbfgs and ceres:bfgs from x0 and keeps the lower end: the same as running the
// two and applying better_of, evaluation for evaluation. From these two starts the legs end in
// different minima, ceres:bfgs lower from the first and nlopt:lbfgs from the second.
TEST(Optimizer, AutoIsItsTwoLegsAndTheBetterEnd) {
  std::vector<std::size_t> winners;
  for (const double b : {-2.2, 4.4}) {
    const ObjectiveFunction lifted = wells;
    Eigen::VectorXd x0(3);
    x0 << -4.1, b, 3.3;
    const Eigen::VectorXd lower = Eigen::VectorXd::Constant(3, -5.0), upper = Eigen::VectorXd::Constant(3, 5.0);
    OptimizerSettings settings;
    EXPECT_EQ(settings.name, "auto");
    const OptimizationResult both = minimize(lifted, x0, lower, upper, settings);
    ASSERT_EQ(gpcomp::train::optimizer_legs("auto").size(), 2u);
    std::vector<OptimizationResult> legs;
    for (const std::string& name : gpcomp::train::optimizer_legs("auto")) {
      settings.name = name;
      legs.push_back(minimize(lifted, x0, lower, upper, settings));
    }
    ASSERT_GT(std::abs(legs[0].value - legs[1].value), 1e-3) << "the legs should end in different minima here";
    const std::size_t winner = legs[1].value < legs[0].value ? 1 : 0;
    EXPECT_EQ(both.evaluations, legs[0].evaluations + legs[1].evaluations);
    EXPECT_EQ(both.value, legs[winner].value);
    EXPECT_TRUE((both.x.array() == legs[winner].x.array()).all());
    EXPECT_TRUE(both.ok);
    const std::string kept = winner == 0 ? "kept nlopt:lbfgs's end" : "kept ceres:bfgs's end";
    EXPECT_TRUE(contains(both.stop_reason, kept)) << both.stop_reason;
    winners.push_back(winner);
  }
  EXPECT_EQ(winners, (std::vector<std::size_t>{1, 0}));
  EXPECT_EQ(gpcomp::train::optimizer_legs("nlopt:slsqp"), std::vector<std::string>{"nlopt:slsqp"});
}

TEST(Optimizer, BetterOfKeepsTheLowestEvaluableEndAndTheEarlierOnATie) {
  const auto leg = [](double value, bool ok, int evaluations) {
    OptimizationResult r;
    r.value = value;
    r.ok = ok;
    r.evaluations = evaluations;
    r.iterations = evaluations / 2;
    r.x = vector2(value, 0.0);
    r.stop_reason = "converged: leg " + std::to_string(evaluations);
    return r;
  };
  using gpcomp::train::better_of;
  const std::vector<std::string> names = {"first", "second", "third"};
  OptimizationResult r = better_of({leg(3.0, true, 10), leg(2.0, true, 20), leg(-9.0, false, 30)}, names);
  EXPECT_EQ(r.value, 2.0);
  EXPECT_EQ(r.x[0], 2.0);
  EXPECT_EQ(r.evaluations, 60);
  EXPECT_EQ(r.iterations, 30);
  EXPECT_TRUE(contains(r.stop_reason, "converged: leg 20; kept second's end")) << r.stop_reason;
  EXPECT_TRUE(contains(r.stop_reason, "first ended 1.0e+00 worse: converged: leg 10")) << r.stop_reason;
  EXPECT_TRUE(contains(r.stop_reason, "third found no evaluable point")) << r.stop_reason;
  r = better_of({leg(2.0, true, 10), leg(2.0, true, 20)}, {"first", "second"});
  EXPECT_TRUE(contains(r.stop_reason, "kept first's end")) << r.stop_reason;
  r = better_of({leg(0.0, false, 10), leg(5.0, true, 20)}, {"first", "second"});
  EXPECT_EQ(r.value, 5.0);
  EXPECT_TRUE(r.ok);
  r = better_of({leg(0.0, false, 10), leg(0.0, false, 20)}, {"first", "second"});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.evaluations, 30);
  EXPECT_TRUE(contains(r.stop_reason, "no backend found an evaluable point; first: converged: leg 10")) << r.stop_reason;
  r = better_of({leg(1.0, true, 7)}, {"only"});
  EXPECT_EQ(r.stop_reason, "converged: leg 7");
  EXPECT_THROW(better_of({}, {}), gpcomp::Error);
  EXPECT_THROW(better_of({leg(1.0, true, 7), leg(2.0, true, 8)}, {"only"}), gpcomp::Error);
}

INSTANTIATE_TEST_SUITE_P(GradientBackends, EveryStopIsChecked, ::testing::Values("nlopt:lbfgs", "ceres:bfgs", "ceres:lbfgs"));

}  // namespace
