// Kernel matrices over a training set and their derivatives, for the trainer.
//
// compute_kernel_matrix fills K_ij = k(z_i, z_j) for the N training rows of Z (N x d). Only the
// lower triangle (diagonal included) of every N x N matrix here is meaningful; the strict upper
// triangle is left untouched. kernel_gradient_contraction then returns, for every kernel
// hyperparameter theta_p (a natural log), the contraction
//     G_p = sum_ij W_ij dK_ij / dtheta_p
// with a symmetric weight matrix W given by its lower triangle. With W = Ky^-1 - alpha alpha^T
// this is -2 times the gradient of the log marginal likelihood (see exact_gp.hpp). No N x N x p
// derivative tensor is formed: each term's derivatives are accumulated column by column, in
// parallel, from the values and squared distances kept by compute_kernel_matrix.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "gpcomp/runtime/kernel.hpp"

namespace gpcomp::train {

// Buffers reused across evaluations at different hyperparameters; owned by the caller, one per
// thread. They grow on first use and keep their size afterwards.
struct KernelMatrixWorkspace {
  std::vector<Eigen::MatrixXd> node_values;  // value of every expression node; root = K
  std::vector<Eigen::MatrixXd> term_inputs;  // u (r2 or Z Z^T) of terms whose derivatives need it
  std::vector<Eigen::MatrixXd> term_panels;  // Z / length scales in row panels, per distance term
  Eigen::MatrixXd weights;                   // W o (dK/dK_term) for one term
  Eigen::MatrixXd scaled_inputs;             // Z / length scales of one term
  int threads = 0;                           // 0: all hardware threads
};

// Fills workspace.node_values; the kernel matrix is workspace.node_values[kernel.root()].
void compute_kernel_matrix(const runtime::Kernel& kernel, const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                           const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                           KernelMatrixWorkspace& workspace);

// The kernel matrix from the last compute_kernel_matrix call.
const Eigen::MatrixXd& kernel_matrix(const runtime::Kernel& kernel, const KernelMatrixWorkspace& workspace);

// G_p = sum_ij W_ij dK_ij/dtheta_p for the kernel's parameters (not the noise). Needs the
// workspace of a compute_kernel_matrix call at the same parameters and inputs.
Eigen::VectorXd kernel_gradient_contraction(const runtime::Kernel& kernel,
                                            const Eigen::Ref<const Eigen::VectorXd>& log_parameters,
                                            const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                            const Eigen::MatrixXd& weights_lower,
                                            KernelMatrixWorkspace& workspace);

// How many N x N matrices a KernelMatrixWorkspace holds for this kernel (node values and stored
// inputs), for memory estimates.
int kernel_matrix_count(const runtime::Kernel& kernel);

// Sum over all i, j of a symmetric matrix given by its lower triangle.
double symmetric_sum(const Eigen::MatrixXd& lower);

}  // namespace gpcomp::train
