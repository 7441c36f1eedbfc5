// Rectangular kernel matrices K(A, B)_ij = k(a_i, b_j) and their derivatives, for the sparse GPs.
//
// compute_cross_kernel fills every expression node's value (rows(A) x rows(B)), root = K(A, B),
// with squared distances r2 = |a/l|^2 + |b/l|^2 - 2 (a/l).(b/l) from one matrix product per
// term, near pairs recomputed from direct differences (the expanded form cancels for them).
// cross_kernel_gradient then returns, for a weight matrix W of the same
// shape, the contractions
//     G_p = sum_ij W_ij dK_ij / dtheta_p        (theta: the kernel's log-hyperparameters)
//     H_ik = sum_j W_ij dK_ij / dA_ik           (only when asked: the gradient in A's rows)
// in O(rows(A) rows(B) d) through matrix products; no derivative tensor is formed. The diagonal
// k(x_i, x_i) of a set of rows and its contraction have their own O(N) functions. The families'
// formulas are the runtime's (kernel.hpp): one definition of each family.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/kernel.hpp"

namespace gpcomp::train {

// Buffers reused across calls; one per thread.
struct CrossKernelWorkspace {
  std::vector<Eigen::MatrixXd> node_values;  // root = K(A, B)
  std::vector<Eigen::MatrixXd> term_inputs;  // u per term: squared scaled distances or A B^T
  std::vector<Eigen::MatrixXd> scaled_a;     // A / l per stationary term
  std::vector<Eigen::MatrixXd> scaled_b;     // B / l per stationary term
  Eigen::MatrixXd weights;                   // W o dK/dK_term
  Eigen::MatrixXd derivative;                // W o s2 df/dr2
  Eigen::MatrixXd product;                   // derivative * B / l
};

// Returns K(A, B), stored in workspace.node_values[kernel.root()].
const Eigen::MatrixXd& compute_cross_kernel(const runtime::Kernel& kernel,
                                            const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                                            const Eigen::Ref<const Eigen::MatrixXd>& a,
                                            const Eigen::Ref<const Eigen::MatrixXd>& b,
                                            CrossKernelWorkspace& workspace);

// Adds G_p into gradient (kernel parameters only) and, when input_gradient is not null, H into
// *input_gradient (rows(A) x d). Needs the workspace of a compute_cross_kernel call at the same
// parameters and inputs.
void cross_kernel_gradient(const runtime::Kernel& kernel, const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                           const Eigen::Ref<const Eigen::MatrixXd>& a, const Eigen::Ref<const Eigen::MatrixXd>& b,
                           const Eigen::MatrixXd& weights, CrossKernelWorkspace& workspace,
                           Eigen::Ref<Eigen::VectorXd> gradient, Eigen::MatrixXd* input_gradient);

// diagonal_i = k(x_i, x_i) for the rows of x.
void kernel_diagonal(const runtime::Kernel& kernel, const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                     const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::VectorXd& diagonal);

// Adds sum_i w_i dk(x_i, x_i)/dtheta_p into gradient.
void kernel_diagonal_gradient(const runtime::Kernel& kernel, const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                              const Eigen::Ref<const Eigen::MatrixXd>& x, const Eigen::VectorXd& weights,
                              Eigen::Ref<Eigen::VectorXd> gradient);

}  // namespace gpcomp::train
