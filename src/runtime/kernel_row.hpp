// Internal to the runtime library. One output's kernel against a set of points, for the models
// that learn in the control loop (OnlineGp, LocalGp):
//   column(n) = k(z, X[0..n)),   evaluate() returns k(z, z)
// with the kernel's terms decoded once from the frozen log-parameters and every scratch vector
// sized at construction for the most points it will see, so that evaluate() allocates nothing.
// X is standardised, one point per row (column-major: a window, an expert's points).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/runtime/model.hpp"

namespace gpcomp::runtime::detail {

class KernelRow {
 public:
  KernelRow() = default;
  // rows: the most points evaluate() is given. The output model must outlive this object.
  KernelRow(const OutputModel& output, Eigen::Index input_dim, Eigen::Index rows);

  // k(z, X) over the first n rows of `points` into column(n); returns k(z, z). n <= rows.
  double evaluate(const Eigen::Ref<const Eigen::MatrixXd>& points, Eigen::Index n, const double* z) noexcept;
  auto column(Eigen::Index n) noexcept { return nodes_.col(root_).head(n); }

 private:
  struct Term {
    KernelFamily family = KernelFamily::squared_exponential;
    double signal_variance = 1.0;
    double own = 0.0;
    Eigen::VectorXd inverse_length_scales;  // stationary terms
  };
  const Kernel* kernel_ = nullptr;
  int root_ = 0;
  std::vector<Term> terms_;
  std::vector<bool> used_nodes_;
  Eigen::MatrixXd nodes_;  // rows x node count
  Eigen::VectorXd node_scalars_, r2_;
};

}  // namespace gpcomp::runtime::detail
