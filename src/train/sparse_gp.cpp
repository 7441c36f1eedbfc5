// FITC and VFE objectives and gradients.
//
// Derivation of the gradient. With Sigma = Qff + G, beta = Sigma^-1 y and R = beta beta^T -
// Sigma^-1, the data-fit part F1 = log N(y | 0, Sigma) changes by dF1 = 1/2 tr(R dSigma). With
// P = Kuu^-1 Kuf, dQff = dKuf^T P + P^T dKuf - P^T dKuu P, so F1's weights on the kernel
// matrices are
//   dF1/dKuf = P R,   dF1/dKuu = -1/2 P R P^T,   dF1/dg_i = 1/2 R_ii,
// and the Woodbury identity turns every piece into M x M or M x block quantities:
//   P beta = Lu^-T c',  c' = Lb^-T c,          beta = (y - A^T c') / g,
//   P Sigma^-1 = Lu^-T B^-1 A G^-1,            P Sigma^-1 P^T = Lu^-T (I - B^-1) Lu^-1,
//   (Sigma^-1)_ii = 1/g_i - (A^T B^-1 A)_ii / g_i^2.
// qff_i = Kuf_i^T Kuu^-1 Kuf_i adds, for a weight h_i = dF/dqff_i, 2 P diag(h) to dF/dKuf and
// -P diag(h) P^T to dF/dKuu. For VFE h_i = 1/(2 s2) and dF/dkff_i = -1/(2 s2) (the trace term);
// for FITC, g_i = s2 + kff_i - qff_i gives h_i = -dF/dg_i and dF/dkff_i = dF/dg_i. Altogether
//   dF/dKuf = Lu^-T [ c' beta^T - B^-1 A G^-1 + 2 A diag(h) ]                 (per block)
//   dF/dKuu = Lu^-T [ -1/2 c' c'^T + 1/2 (I - B^-1) - A diag(h) A^T ] Lu^-1     (once)
// and dF/dlog s2 = s2 (sum_i dF/dg_i [+ VFE: sum (kff - qff) / (2 s2^2)]). The contractions with
// the kernel derivatives are in cross_kernel.cpp; U enters K(U, U) twice, hence a factor 2 there.
#include "gpcomp/train/sparse_gp.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "gpcomp/train/cross_kernel.hpp"
#include "gpcomp/runtime/error.hpp"
#include "detail/parallel.hpp"

namespace gpcomp::train {
using runtime::Kernel;
using runtime::ModelMethod;
using runtime::is_sparse;
using runtime::method_name;

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct BlockScratch {
  CrossKernelWorkspace kernel;
  MatrixXd a;        // Lu^-1 Kuf_b, later reused
  MatrixXd product;  // B^-1 A_b
  MatrixXd inner;    // the bracket of dF/dKuf, then dF/dKuf itself
  VectorXd kff, qff, g;
  // The block's rows, copied: a block laid out the same way whichever process holds it gives
  // Eigen's vectorised loops the same alignment, hence the same last bits.
  MatrixXd x, h;
  VectorXd y;
};

// One group's partial sums. Pass 1: the lower triangle of sum A_b G_b^-1 A_b^T, sum A_b G_b^-1 y_b,
// with a basis sum A_b G_b^-1 H_b, sum H_b^T G_b^-1 H_b and sum H_b^T G_b^-1 y_b, then
// sum log g, sum y^2 / g, sum kff, sum qff. Pass 2: the kernel gradient, the inducing gradient,
// for FITC the lower triangle of sum A_b diag(h_b) A_b^T, and sum_i dF/dg_i. Each lives in one
// column of a matrix (a column per group held), the layout RowSplit::sum_groups adds.
struct GroupSums {
  MatrixXd aga, agh, hgh, inducing_gradient;
  VectorXd agy, hgy, gradient;
  double log_g = 0.0, y2_g = 0.0, kff = 0.0, qff = 0.0, noise = 0.0;
};

// Process 0's verdict on a step, so that every process takes the same branch around the
// collective calls that follow.
bool agreed(bool ok, const RowSplit& split, std::string& failure) {
  if (split.processes() == 1) return ok;
  MatrixXd flag = MatrixXd::Constant(1, 1, ok ? 1.0 : 0.0);
  split.broadcast(flag);
  const bool first_ok = flag(0, 0) != 0.0;
  if (ok && !first_ok) failure = "the evaluation failed on process 0";
  return first_ok;
}

Index lower_size(Index m) { return m * (m + 1) / 2; }

// Packs (or with unpack, restores) the lower triangle of an m x m matrix, column by column.
void pack_lower(const MatrixXd& a, double* out) {
  for (Index j = 0; j < a.cols(); ++j) {
    const Index len = a.rows() - j;
    std::copy_n(a.col(j).tail(len).data(), len, out);
    out += len;
  }
}
void unpack_lower(const double* in, MatrixXd& a) {
  for (Index j = 0; j < a.cols(); ++j) {
    const Index len = a.rows() - j;
    std::copy_n(in, len, a.col(j).tail(len).data());
    in += len;
  }
}

// Writes (pack) or reads (unpack) the pieces of one pass in a fixed order.
class Packer {
 public:
  explicit Packer(double* at) : at_(at) {}
  void put(const MatrixXd& a) { at_ = std::copy_n(a.data(), a.size(), at_); }
  void put(const VectorXd& v) { at_ = std::copy_n(v.data(), v.size(), at_); }
  void put(double x) { *at_++ = x; }
  void put_lower(const MatrixXd& a) {
    pack_lower(a, at_);
    at_ += lower_size(a.rows());
  }
  void get(MatrixXd& a) { a = Eigen::Map<const MatrixXd>(take(a.size()), a.rows(), a.cols()); }
  void get(VectorXd& v) { v = Eigen::Map<const VectorXd>(take(v.size()), v.size()); }
  void get(double& x) { x = *take(1); }
  void get_lower(MatrixXd& a) { unpack_lower(take(lower_size(a.rows())), a); }

 private:
  const double* take(Index n) {
    const double* from = at_;
    at_ += n;
    return from;
  }
  double* at_;
};

// Runs fill(group, thread, column) for each group this process holds, on up to `threads`
// threads, and returns the columns' sum in group order. One process folds each wave of
// `threads` groups into the running sum as it goes (memory: `threads` columns); split over
// processes, every held group's column is kept for RowSplit::sum_groups' chain.
template <class Fill>
VectorXd sum_over_groups(Index length, const GroupRange& own, int threads, const RowSplit& split, Fill&& fill) {
  if (split.processes() > 1) {
    MatrixXd partials(length, own.count());
    detail::parallel_chunks_with_thread(own.count(), threads,
                                        [&](int local, int ti) { fill(own.first + local, ti, partials.col(local).data()); });
    return split.sum_groups(partials, own.first);
  }
  VectorXd sum = VectorXd::Zero(length);
  MatrixXd wave(length, threads);
  for (int first = own.first; first < own.last; first += threads) {
    const int count = std::min(threads, own.last - first);
    detail::parallel_chunks_with_thread(count, threads, [&](int i, int ti) { fill(first + i, ti, wave.col(i).data()); });
    for (int i = 0; i < count; ++i) {
      if (first == own.first && i == 0) {
        sum = wave.col(0);  // as RowSplit::sum_groups: the first group's sum, then the others added
      } else {
        sum += wave.col(i);
      }
    }
  }
  return sum;
}

Index pass1_size(Index m, Index p) { return lower_size(m) + m + m * p + p * p + p + 4; }
void pass1(Packer& k, GroupSums& s, bool write) {
  if (write) {
    k.put_lower(s.aga), k.put(s.agy), k.put(s.agh), k.put(s.hgh), k.put(s.hgy);
    k.put(s.log_g), k.put(s.y2_g), k.put(s.kff), k.put(s.qff);
  } else {
    k.get_lower(s.aga), k.get(s.agy), k.get(s.agh), k.get(s.hgh), k.get(s.hgy);
    k.get(s.log_g), k.get(s.y2_g), k.get(s.kff), k.get(s.qff);
  }
}
Index pass2_size(Index pk, Index m, Index d, bool inducing, bool fitc) {
  return pk + (inducing ? m * d : 0) + (fitc ? lower_size(m) : 0) + 1;
}
void pass2(Packer& k, GroupSums& s, bool fitc, bool write) {
  if (write) {
    k.put(s.gradient), k.put(s.inducing_gradient);
    if (fitc) k.put_lower(s.aga);
    k.put(s.noise);
  } else {
    k.get(s.gradient), k.get(s.inducing_gradient);
    if (fitc) k.get_lower(s.aga);
    k.get(s.noise);
  }
}

// The SparseGp members one evaluation reads.
struct SparseProblem {
  const Kernel& kernel;
  const MatrixXd& inputs;
  const VectorXd& targets;
  const MatrixXd& basis;     // H
  const MatrixXd& inducing;  // U
  const SparseGpOptions& options;
  Index total_rows;
};

// What one evaluation carries from stage to stage: the point, the row layout, then each stage's
// results in the order the stages fill them, and the evaluation being built.
struct EvaluationState {
  EvaluationState(const SparseProblem& problem, const VectorXd& theta, bool with_gradient, bool with_inducing_gradient,
                  const RowSplit& split)
      : problem(problem), split(split), with_gradient(with_gradient), with_inducing_gradient(with_inducing_gradient),
        vfe(problem.options.method == ModelMethod::vfe), m(problem.inducing.rows()), d(problem.inputs.cols()),
        p(problem.basis.cols()), pk(problem.kernel.parameter_count()), kernel_theta(theta.head(pk)),
        s2(std::exp(theta[theta.size() - 1])),
        lay(row_groups(problem.total_rows, std::max<Index>(1, problem.options.block_rows))),
        own(held_groups(problem.total_rows, lay.block_rows, split)),
        threads(std::max(1, std::min(detail::resolve_threads(problem.options.threads), std::max(1, own.count())))),
        scratch(static_cast<std::size_t>(threads)), groups(static_cast<std::size_t>(threads)) {}

  const SparseProblem& problem;
  const RowSplit& split;
  const bool with_gradient, with_inducing_gradient;
  const bool vfe;
  const Index m, d, p, pk;  // inducing inputs, input dimension, basis columns, kernel parameters
  const Eigen::Ref<const VectorXd> kernel_theta;
  const double s2;  // noise variance
  const RowGroups lay;
  const GroupRange own;
  const int threads;
  std::vector<BlockScratch> scratch;  // one per thread
  std::vector<GroupSums> groups;      // one group's sums per thread at a time

  CrossKernelWorkspace uu;  // K(U, U)'s, kept for its gradient
  MatrixXd lu;              // Kuu + jitter I = Lu Lu^T
  GroupSums total;          // pass 1 over every row
  MatrixXd lb;              // B = Lb Lb^T
  VectorXd c;               // Lb^-1 A G^-1 y, with a basis Lb^-1 A G^-1 (y - H beta)
  MatrixXd ch;              // Lb^-1 A G^-1 H
  BasisIntegral integral;
  MatrixXd basis_weights, c_prime, b_inverse;  // for the gradient pass
  SparseEvaluation result;
};

// Kuu + jitter I = Lu Lu^T, agreed with process 0.
bool factor_inducing_kernel(EvaluationState& e) {
  const SparseProblem& problem = e.problem;
  const MatrixXd kuu = compute_cross_kernel(problem.kernel, e.kernel_theta, problem.inducing, problem.inducing, e.uu);
  CholeskyReport report;
  if (!kuu.allFinite()) {
    e.result.failure = "K(U, U) is not finite";
  } else {
    report = factorize_with_jitter(kuu, 0.0, e.lu, problem.options.jitter);
    if (!report.ok) {
      std::ostringstream msg;
      msg << "Cholesky factorisation of K(U, U) failed even with jitter " << report.jitter
          << ": inducing inputs too close together for these length scales";
      e.result.failure = msg.str();
    }
  }
  if (!agreed(kuu.allFinite() && report.ok, e.split, e.result.failure)) return false;
  e.lu.triangularView<Eigen::StrictlyUpper>().setZero();
  e.result.jitter = report.jitter;
  return true;
}

// The block's rows (copied), Kuf_b (kept in the scratch's kernel workspace), A_b, kff, qff and
// g for block b.
void prepare_block(const EvaluationState& e, Index b, BlockScratch& s) {
  const SparseProblem& problem = e.problem;
  const Index r0 = b * e.lay.block_rows - e.own.first_row, nb = std::min(e.lay.block_rows, e.lay.rows - b * e.lay.block_rows);
  s.x = problem.inputs.middleRows(r0, nb);
  s.y = problem.targets.segment(r0, nb);
  s.h = problem.basis.middleRows(r0, nb);
  s.a = compute_cross_kernel(problem.kernel, e.kernel_theta, problem.inducing, s.x, s.kernel);
  triangular_solve_lower(e.lu, false, s.a);
  s.qff = s.a.colwise().squaredNorm().transpose();
  kernel_diagonal(problem.kernel, e.kernel_theta, s.x, s.kff);
  if (e.vfe) {
    s.g.setConstant(nb, e.s2);
  } else {
    s.g = (s.kff - s.qff).cwiseMax(0.0).array() + e.s2;
  }
}

// Adds one prepared block's pass-1 terms into sums; s.a ends up scaled to A_b G_b^-1/2.
void add_block_statistics(const EvaluationState& e, BlockScratch& s, GroupSums& sums) {
  const VectorXd& yb = s.y;
  const VectorXd inverse_g = s.g.cwiseInverse();
  sums.agy.noalias() += s.a * yb.cwiseProduct(inverse_g);
  if (e.p > 0) {
    const MatrixXd& hb = s.h;
    const MatrixXd hg = inverse_g.asDiagonal() * hb;
    sums.agh.noalias() += s.a * hg;
    sums.hgh.noalias() += hb.transpose() * hg;
    sums.hgy.noalias() += hg.transpose() * yb;
  }
  sums.log_g += s.g.array().log().sum();
  sums.y2_g += yb.cwiseAbs2().dot(inverse_g);
  sums.kff += s.kff.sum();
  sums.qff += s.qff.sum();
  s.a *= inverse_g.cwiseSqrt().asDiagonal();
  symmetric_rank_k_update_lower(s.a, 1.0, 1.0, sums.aga);
}

// Pass 1: the sufficient statistics over every row, into e.total.
void sum_statistics(EvaluationState& e) {
  const Index m = e.m, p = e.p;
  VectorXd summed = sum_over_groups(pass1_size(m, p), e.own, e.threads, e.split, [&](int gi, int ti, double* out_column) {
    GroupSums& sums = e.groups[static_cast<std::size_t>(ti)];
    BlockScratch& s = e.scratch[static_cast<std::size_t>(ti)];
    sums.aga = MatrixXd::Zero(m, m);
    sums.agy = VectorXd::Zero(m);
    sums.agh = MatrixXd::Zero(m, p);
    sums.hgh = MatrixXd::Zero(p, p);
    sums.hgy = VectorXd::Zero(p);
    sums.log_g = sums.y2_g = sums.kff = sums.qff = 0.0;
    for (Index b = e.lay.first_block(gi); b < e.lay.first_block(gi + 1); ++b) {
      prepare_block(e, b, s);
      add_block_statistics(e, s, sums);
    }
    Packer out(out_column);
    pass1(out, sums, true);
  });
  GroupSums& total = e.total;
  total.aga = MatrixXd::Zero(m, m);
  total.agy.resize(m);
  total.agh.resize(m, p);
  total.hgh.resize(p, p);
  total.hgy.resize(p);
  Packer in(summed.data());
  pass1(in, total, false);
}

// B = I + A G^-1 A^T = Lb Lb^T, c and the objective without the basis.
bool factor_whitened_system(EvaluationState& e, Index rows) {
  const GroupSums& total = e.total;
  SparseEvaluation& result = e.result;
  e.lb = total.aga;
  e.lb.diagonal().array() += 1.0;
  if (!e.lb.allFinite() || !cholesky_in_place(e.lb)) {
    result.failure = "I + A G^-1 A^T is not positive definite (not finite)";
    return false;
  }
  e.lb.triangularView<Eigen::StrictlyUpper>().setZero();
  e.c = total.agy;
  triangular_solve_lower(e.lb, false, e.c);
  const double n = static_cast<double>(rows);
  result.value = -0.5 * (total.y2_g - e.c.squaredNorm()) - 0.5 * total.log_g - e.lb.diagonal().array().log().sum() -
                 0.5 * n * std::log(2.0 * std::numbers::pi);
  if (e.vfe) result.value -= (total.kff - total.qff) / (2.0 * e.s2);
  if (!std::isfinite(result.value)) {
    result.failure = "sparse objective is not finite";
    return false;
  }
  return true;
}

// What the data say about beta (Ch, then H^T Sigma^-1 H and H^T Sigma^-1 y), or an empty
// evidence without a basis.
BasisEvidence evidence_without_prior(EvaluationState& e) {
  if (e.p == 0) return {MatrixXd(0, 0), VectorXd(0), e.result.value};
  e.ch = e.total.agh;
  triangular_solve_lower(e.lb, false, e.ch);
  return {e.total.hgh - e.ch.transpose() * e.ch, e.total.hgy - e.ch.transpose() * e.c, e.result.value};
}

// Integrates beta out under the prior: the objective's change, and c for y - H beta.
bool integrate_out_basis(EvaluationState& e, const BasisEvidence& evidence) {
  if (e.p == 0) return true;
  if (!integrate_basis(e.problem.options.basis_prior, evidence.gram, evidence.projection, e.integral, e.result.failure)) {
    return false;
  }
  e.result.value += e.integral.log_likelihood_change;
  e.c.noalias() -= e.ch * e.integral.mean;  // Lb^-1 A G^-1 (y - H beta)
  return true;
}

// The pieces the gradient pass reuses: c' for the data term's 1 + p vectors (y - H beta, then
// the columns of H R_A^-T) and B^-1.
bool prepare_gradient_pass(EvaluationState& e) {
  const Index m = e.m, p = e.p;
  e.c_prime.resize(m, 1 + p);  // basis_weights: R_A^-T (p x p)
  e.c_prime.col(0) = e.c;
  if (p > 0) {
    e.basis_weights = e.integral.factor.transpose().triangularView<Eigen::Upper>().solve(MatrixXd::Identity(p, p));
    e.c_prime.rightCols(p) = e.ch * e.basis_weights;
  }
  triangular_solve_lower(e.lb, true, e.c_prime);
  e.b_inverse = e.lb;
  if (!invert_from_cholesky(e.b_inverse)) {
    e.result.failure = "inverse of I + A G^-1 A^T failed";
    return false;
  }
  e.b_inverse = e.b_inverse.selfadjointView<Eigen::Lower>();
  return true;
}

// Adds one prepared block's contractions with the weights on Kuf and kff into sums (gradient,
// inducing gradient, noise term and, for FITC, A diag(h) A^T).
void add_block_gradient(const EvaluationState& e, BlockScratch& s, GroupSums& sums) {
  const SparseProblem& problem = e.problem;
  const Index m = e.m, p = e.p, nb = s.g.size();
  const MatrixXd& xb = s.x;
  const VectorXd inverse_g = s.g.cwiseInverse();
  MatrixXd data(nb, 1 + p);  // the vectors u, then Sigma^-1 u = (u - A^T c') / g
  data.col(0) = s.y;
  if (p > 0) {
    const MatrixXd& hb = s.h;
    data.col(0).noalias() -= hb * e.integral.mean;
    data.rightCols(p).noalias() = hb * e.basis_weights;
  }
  data.noalias() -= s.a.transpose() * e.c_prime;
  const MatrixXd beta = inverse_g.asDiagonal() * data;
  s.product.resize(m, nb);
  matrix_product(e.b_inverse, s.a, 1.0, 0.0, s.product);
  const VectorXd quad = s.a.cwiseProduct(s.product).colwise().sum().transpose();
  const VectorXd dg = 0.5 * (beta.rowwise().squaredNorm() - inverse_g + quad.cwiseProduct(inverse_g.cwiseAbs2()));
  sums.noise += dg.sum();
  VectorXd h, wk;
  if (e.vfe) {
    h.setConstant(nb, 0.5 / e.s2);
    wk.setConstant(nb, -0.5 / e.s2);
  } else {
    h = -dg;
    wk = dg;
  }
  s.inner = s.a * (2.0 * h).asDiagonal();
  if (!e.vfe) sums.aga.noalias() += s.inner * s.a.transpose() * 0.5;  // A diag(h) A^T
  s.inner -= s.product * inverse_g.asDiagonal();
  s.inner.noalias() += e.c_prime * beta.transpose();  // sum over the 1 + p vectors
  triangular_solve_lower(e.lu, true, s.inner);
  cross_kernel_gradient(problem.kernel, e.kernel_theta, problem.inducing, xb, s.inner, s.kernel, sums.gradient,
                        e.with_inducing_gradient ? &sums.inducing_gradient : nullptr);
  kernel_diagonal_gradient(problem.kernel, e.kernel_theta, xb, wk, sums.gradient);
}

// Pass 2's totals over every row.
struct RowGradient {
  VectorXd gradient;           // kernel parameters, then (still 0) log noise
  MatrixXd inducing_gradient;  // the rows' part of dF/dU; M x d or empty
  MatrixXd aha;                // A diag(h) A^T (FITC only; full)
  double noise = 0.0;          // sum_i dF/dg_i
};

// Pass 2: the weights on Kuf, contracted block by block.
RowGradient sum_row_gradient(EvaluationState& e) {
  const Index m = e.m, d = e.d, pk = e.pk;
  const bool fitc = !e.vfe;
  const Index inducing_rows = e.with_inducing_gradient ? m : 0;
  VectorXd summed = sum_over_groups(pass2_size(pk, m, d, e.with_inducing_gradient, fitc), e.own, e.threads, e.split,
                                    [&](int gi, int ti, double* out_column) {
    GroupSums& sums = e.groups[static_cast<std::size_t>(ti)];
    BlockScratch& s = e.scratch[static_cast<std::size_t>(ti)];
    sums.gradient = VectorXd::Zero(pk);
    sums.inducing_gradient = MatrixXd::Zero(inducing_rows, d);
    if (fitc) sums.aga = MatrixXd::Zero(m, m);
    sums.noise = 0.0;
    for (Index b = e.lay.first_block(gi); b < e.lay.first_block(gi + 1); ++b) {
      prepare_block(e, b, s);
      add_block_gradient(e, s, sums);
    }
    Packer out(out_column);
    pass2(out, sums, fitc, true);
  });
  RowGradient row;
  row.gradient = VectorXd::Zero(pk + 1);
  row.aha = MatrixXd::Zero(m, m);
  GroupSums sums;
  sums.gradient.resize(pk);
  sums.inducing_gradient.resize(inducing_rows, d);
  if (fitc) sums.aga = MatrixXd::Zero(m, m);
  Packer in(summed.data());
  pass2(in, sums, fitc, false);
  row.gradient.head(pk) = sums.gradient;
  row.inducing_gradient = sums.inducing_gradient;
  if (fitc) row.aha = sums.aga.selfadjointView<Eigen::Lower>();
  row.noise = sums.noise;
  return row;
}

// Adds the weights on Kuu (contracted once against dK(U, U)) and the noise term to the rows'
// gradient, into e.result.
void finish_gradient(EvaluationState& e, RowGradient row) {
  const SparseProblem& problem = e.problem;
  const Index m = e.m, d = e.d, pk = e.pk;
  const double s2 = e.s2;
  if (e.vfe) {
    row.aha = 0.5 * e.total.aga;  // A diag(1/(2 s2)) A^T = (A A^T / s2) / 2
    row.aha = row.aha.selfadjointView<Eigen::Lower>();
    row.noise += (e.total.kff - e.total.qff) / (2.0 * s2 * s2);
  }
  MatrixXd wuu = 0.5 * (MatrixXd::Identity(m, m) - e.b_inverse) - 0.5 * e.c_prime * e.c_prime.transpose() - row.aha;  // c' c'^T: all 1 + p
  triangular_solve_lower(e.lu, true, wuu);  // Lu^-T W
  wuu.transposeInPlace();                   // W Lu^-1 (the bracket is symmetric)
  triangular_solve_lower(e.lu, true, wuu);  // Lu^-T W Lu^-1
  wuu = 0.5 * (wuu + wuu.transpose()).eval();
  MatrixXd uu_inducing = MatrixXd::Zero(e.with_inducing_gradient ? m : 0, d);
  cross_kernel_gradient(problem.kernel, e.kernel_theta, problem.inducing, problem.inducing, wuu, e.uu, row.gradient.head(pk),
                        e.with_inducing_gradient ? &uu_inducing : nullptr);
  if (e.with_inducing_gradient) row.inducing_gradient += 2.0 * uu_inducing;
  row.gradient[pk] = s2 * row.noise;
  if (!row.gradient.allFinite() || !row.inducing_gradient.allFinite()) {
    e.result.failure = "sparse objective gradient is not finite";
    return;
  }
  e.result.gradient = std::move(row.gradient);
  e.result.inducing_gradient = std::move(row.inducing_gradient);
  e.result.ok = true;
}

}  // namespace

SparseGp::SparseGp(Kernel kernel, MatrixXd inputs, VectorXd targets, MatrixXd inducing, SparseGpOptions options,
                   MatrixXd basis)
    : kernel_(std::move(kernel)), inputs_(std::move(inputs)), targets_(std::move(targets)), options_(options),
      basis_(std::move(basis)) {
  if (inputs_.rows() != targets_.size()) {
    throw Error(ErrorCode::bad_parameter, "sparse GP: " + std::to_string(inputs_.rows()) + " input rows but " +
                                              std::to_string(targets_.size()) + " targets");
  }
  if (inputs_.cols() != kernel_.input_dim()) {
    throw Error(ErrorCode::bad_parameter, "sparse GP: kernel expects " + std::to_string(kernel_.input_dim()) +
                                              " inputs, data have " + std::to_string(inputs_.cols()));
  }
  if (!is_sparse(options_.method)) {
    throw Error(ErrorCode::usage, std::string("SparseGpOptions::method must be fitc or vfe, got ") + method_name(options_.method));
  }
  if (basis_.cols() == 0) basis_.resize(inputs_.rows(), 0);
  if (basis_.rows() != inputs_.rows()) {
    throw Error(ErrorCode::bad_parameter, "sparse GP: " + std::to_string(basis_.rows()) + " basis rows but " +
                                              std::to_string(inputs_.rows()) + " input rows");
  }
  if (!basis_.allFinite()) throw Error(ErrorCode::bad_parameter, "sparse GP: the basis columns are not finite");
  const RowSplit& split = options_.split ? *options_.split : single_process();
  total_rows_ = split.total(inputs_.rows());
  const GroupRange own = held_groups(total_rows_, std::max<Index>(1, options_.block_rows), split);
  if (own.rows() != inputs_.rows()) {
    throw Error(ErrorCode::bad_parameter, "sparse GP: this process holds " + std::to_string(inputs_.rows()) +
                                              " rows, its row groups have " + std::to_string(own.rows()));
  }
  if (total_rows_ < 1) throw Error(ErrorCode::too_few_rows, "sparse GP needs at least one training row");
  check_basis_prior(options_.basis_prior, basis_.cols(), total_rows_, "sparse GP");
  set_inducing(inducing);
}

void SparseGp::set_inducing(const MatrixXd& inducing) {
  if (inducing.rows() < 1 || inducing.cols() != inputs_.cols()) {
    throw Error(ErrorCode::bad_parameter, "sparse GP: inducing inputs must be M x " + std::to_string(inputs_.cols()) +
                                              " with M >= 1, got " + std::to_string(inducing.rows()) + " x " +
                                              std::to_string(inducing.cols()));
  }
  if (!inducing.allFinite()) throw Error(ErrorCode::bad_parameter, "sparse GP: inducing inputs are not finite");
  inducing_ = inducing;
}

SparseEvaluation SparseGp::objective(const Eigen::Ref<const VectorXd>& requested, bool with_gradient,
                                     bool with_inducing_gradient) {
  evidence_ready_ = false;
  if (requested.size() != parameter_count()) {
    throw Error(ErrorCode::bad_parameter, "sparse GP: expected " + std::to_string(parameter_count()) +
                                              " hyperparameters, got " + std::to_string(requested.size()));
  }
  with_gradient = with_gradient || with_inducing_gradient;
  const RowSplit& split = options_.split ? *options_.split : single_process();
  VectorXd theta = requested;
  if (split.processes() == 1) return evaluate(theta, with_gradient, with_inducing_gradient, split);
  // Every process evaluates at process 0's point and returns process 0's result, so that the
  // optimisers take the same steps even where two machines' arithmetic differs in a last bit.
  split.broadcast(theta);
  split.broadcast(inducing_);
  SparseEvaluation result = evaluate(theta, with_gradient, with_inducing_gradient, split);
  const Index gradients = with_gradient ? parameter_count() : 0;
  const Index inducing = with_inducing_gradient ? inducing_.size() : 0;
  MatrixXd shared = MatrixXd::Zero(3 + gradients + inducing, 1);
  shared(0, 0) = result.ok ? 1.0 : 0.0;
  shared(1, 0) = result.value;
  shared(2, 0) = result.jitter;
  if (result.ok && gradients > 0) shared.col(0).segment(3, gradients) = result.gradient;
  if (result.ok && inducing > 0) {
    shared.col(0).tail(inducing) = Eigen::Map<const VectorXd>(result.inducing_gradient.data(), inducing);
  }
  split.broadcast(shared);
  const bool was_ok = result.ok;
  result.ok = shared(0, 0) != 0.0;
  result.value = shared(1, 0);
  result.jitter = shared(2, 0);
  if (result.ok) {
    result.gradient = shared.col(0).segment(3, gradients);
    result.inducing_gradient = Eigen::Map<const MatrixXd>(shared.data() + 3 + gradients, with_inducing_gradient ? inducing_.rows() : 0,
                                                          inducing_.cols());
  } else if (was_ok) {
    result.failure = "the evaluation failed on process 0";
  }
  return result;
}

SparseEvaluation SparseGp::evaluate(const VectorXd& theta, bool with_gradient, bool with_inducing_gradient,
                                    const RowSplit& split) {
  if (!theta.allFinite() || !inducing_.allFinite()) {
    SparseEvaluation result;
    result.failure = "hyperparameters or inducing inputs are not finite";
    return result;
  }
  const SparseProblem problem{kernel_, inputs_, targets_, basis_, inducing_, options_, total_rows_};
  EvaluationState e(problem, theta, with_gradient, with_inducing_gradient, split);
  if (!factor_inducing_kernel(e)) return std::move(e.result);
  sum_statistics(e);

  // Between the passes; each failure is agreed with process 0 before the next collective (or
  // the end). The evidence is kept even when the basis' integral then fails.
  bool ok = factor_whitened_system(e, rows());
  if (ok) {
    last_evidence_ = evidence_without_prior(e);
    evidence_ready_ = true;
    ok = integrate_out_basis(e, last_evidence_);
  }
  if (ok) {
    last_lu_ = e.lu;
    last_lb_ = e.lb;
    last_c_ = e.c;
    last_ch_ = e.ch;
    last_integral_ = e.integral;
    if (with_gradient) {
      ok = prepare_gradient_pass(e);
    } else {
      e.result.ok = true;
    }
  }
  if (!agreed(ok, split, e.result.failure)) {
    e.result.ok = false;
    return std::move(e.result);
  }
  if (!with_gradient) return std::move(e.result);

  finish_gradient(e, sum_row_gradient(e));
  return std::move(e.result);
}

SparsePosterior SparseGp::posterior(const Eigen::Ref<const VectorXd>& theta) {
  const SparseEvaluation check = objective(theta, false);
  if (!check.ok) throw Error(ErrorCode::numerical, "sparse GP posterior: " + check.failure);
  SparsePosterior post;
  post.alpha = last_c_;
  triangular_solve_lower(last_lb_, true, post.alpha);
  triangular_solve_lower(last_lu_, true, post.alpha);
  post.posterior_cholesky = last_lb_;
  post.inducing_cholesky = last_lu_;
  post.jitter = check.jitter;
  post.objective = check.value;
  if (basis_.cols() > 0) {
    post.basis.mean = last_integral_.mean;
    const MatrixXd r_inverse = last_integral_.factor.triangularView<Eigen::Lower>().solve(
        MatrixXd::Identity(basis_.cols(), basis_.cols()));
    post.basis.covariance = r_inverse.transpose() * r_inverse;
    post.basis_solve = last_ch_;
    triangular_solve_lower(last_lb_, true, post.basis_solve);
    triangular_solve_lower(last_lu_, true, post.basis_solve);
  }
  if (!post.alpha.allFinite() || !post.posterior_cholesky.allFinite()) {
    throw Error(ErrorCode::numerical, "sparse GP posterior is not finite");
  }
  return post;
}

BasisEvidence SparseGp::basis_evidence(const Eigen::Ref<const VectorXd>& theta) {
  // The evidence is stored before the prior is applied, so the prior cannot make this fail.
  const SparseEvaluation check = objective(theta, false);
  if (!check.ok && !evidence_ready_) throw Error(ErrorCode::numerical, "sparse GP: " + check.failure);
  return last_evidence_;
}

void sparse_predict(const Kernel& kernel, const Eigen::Ref<const VectorXd>& theta, const MatrixXd& inducing,
                    const SparsePosterior& post, const MatrixXd& x, VectorXd& mean, VectorXd& variance) {
  const auto kernel_theta = theta.head(kernel.parameter_count());
  CrossKernelWorkspace ws;
  const MatrixXd kux = compute_cross_kernel(kernel, kernel_theta, inducing, x, ws);
  mean = kux.transpose() * post.alpha;
  MatrixXd v1 = kux;
  triangular_solve_lower(post.inducing_cholesky, false, v1);
  MatrixXd v2 = v1;
  triangular_solve_lower(post.posterior_cholesky, false, v2);
  VectorXd prior;
  kernel_diagonal(kernel, kernel_theta, x, prior);
  variance = (prior - v1.colwise().squaredNorm().transpose() + v2.colwise().squaredNorm().transpose()).cwiseMax(0.0);
}

}  // namespace gpcomp::train
