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
  SparseEvaluation result;
  if (!theta.allFinite() || !inducing_.allFinite()) {
    result.failure = "hyperparameters or inducing inputs are not finite";
    return result;
  }
  const bool vfe = options_.method == ModelMethod::vfe;
  const Index m = inducing_.rows(), d = inputs_.cols(), p = basis_.cols();
  const Index pk = kernel_.parameter_count();
  const auto kernel_theta = theta.head(pk);
  const double s2 = std::exp(theta[theta.size() - 1]);

  // Kuu + jitter I = Lu Lu^T.
  CrossKernelWorkspace uu;
  const MatrixXd kuu = compute_cross_kernel(kernel_, kernel_theta, inducing_, inducing_, uu);
  MatrixXd lu;
  CholeskyReport report;
  if (!kuu.allFinite()) {
    result.failure = "K(U, U) is not finite";
  } else {
    report = factorize_with_jitter(kuu, 0.0, lu, options_.jitter);
    if (!report.ok) {
      std::ostringstream msg;
      msg << "Cholesky factorisation of K(U, U) failed even with jitter " << report.jitter
          << ": inducing inputs too close together for these length scales";
      result.failure = msg.str();
    }
  }
  if (!agreed(kuu.allFinite() && report.ok, split, result.failure)) return result;
  lu.triangularView<Eigen::StrictlyUpper>().setZero();
  result.jitter = report.jitter;

  const RowGroups lay = row_groups(total_rows_, std::max<Index>(1, options_.block_rows));
  const GroupRange own = held_groups(total_rows_, lay.block_rows, split);
  const int threads = std::max(1, std::min(detail::resolve_threads(options_.threads), std::max(1, own.count())));
  std::vector<BlockScratch> scratch(static_cast<std::size_t>(threads));
  std::vector<GroupSums> groups(static_cast<std::size_t>(threads));  // one group's sums per thread at a time

  // The block's rows (copied), Kuf_b (kept in the scratch's kernel workspace), A_b, kff, qff and
  // g for one block.
  const auto prepare_block = [&](Index b, BlockScratch& s) {
    const Index r0 = b * lay.block_rows - own.first_row, nb = std::min(lay.block_rows, lay.rows - b * lay.block_rows);
    s.x = inputs_.middleRows(r0, nb);
    s.y = targets_.segment(r0, nb);
    s.h = basis_.middleRows(r0, nb);
    s.a = compute_cross_kernel(kernel_, kernel_theta, inducing_, s.x, s.kernel);
    triangular_solve_lower(lu, false, s.a);
    s.qff = s.a.colwise().squaredNorm().transpose();
    kernel_diagonal(kernel_, kernel_theta, s.x, s.kff);
    if (vfe) {
      s.g.setConstant(nb, s2);
    } else {
      s.g = (s.kff - s.qff).cwiseMax(0.0).array() + s2;
    }
  };

  // Pass 1: the sufficient statistics.
  VectorXd summed = sum_over_groups(pass1_size(m, p), own, threads, split, [&](int gi, int ti, double* out_column) {
    GroupSums& sums = groups[static_cast<std::size_t>(ti)];
    BlockScratch& s = scratch[static_cast<std::size_t>(ti)];
    sums.aga = MatrixXd::Zero(m, m);
    sums.agy = VectorXd::Zero(m);
    sums.agh = MatrixXd::Zero(m, p);
    sums.hgh = MatrixXd::Zero(p, p);
    sums.hgy = VectorXd::Zero(p);
    sums.log_g = sums.y2_g = sums.kff = sums.qff = 0.0;
    for (Index b = lay.first_block(gi); b < lay.first_block(gi + 1); ++b) {
      prepare_block(b, s);
      const VectorXd& yb = s.y;
      const VectorXd inverse_g = s.g.cwiseInverse();
      sums.agy.noalias() += s.a * yb.cwiseProduct(inverse_g);
      if (p > 0) {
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
    Packer out(out_column);
    pass1(out, sums, true);
  });
  GroupSums total;
  {
    total.aga = MatrixXd::Zero(m, m);
    total.agy.resize(m);
    total.agh.resize(m, p);
    total.hgh.resize(p, p);
    total.hgy.resize(p);
    Packer in(summed.data());
    pass1(in, total, false);
  }

  // Between the passes: B, c, the value, beta's integral and, for the gradient, B^-1. Each
  // failure is agreed with process 0 before the next collective (or the end).
  MatrixXd lb, ch, basis_weights, c_prime, b_inverse;
  VectorXd c;
  BasisIntegral integral;
  const auto between_passes = [&]() -> bool {
    lb = total.aga;
    lb.diagonal().array() += 1.0;
    if (!lb.allFinite() || !cholesky_in_place(lb)) {
      result.failure = "I + A G^-1 A^T is not positive definite (not finite)";
      return false;
    }
    lb.triangularView<Eigen::StrictlyUpper>().setZero();
    c = total.agy;
    triangular_solve_lower(lb, false, c);
    const double n = static_cast<double>(rows());
    result.value = -0.5 * (total.y2_g - c.squaredNorm()) - 0.5 * total.log_g - lb.diagonal().array().log().sum() -
                   0.5 * n * std::log(2.0 * std::numbers::pi);
    if (vfe) result.value -= (total.kff - total.qff) / (2.0 * s2);
    if (!std::isfinite(result.value)) {
      result.failure = "sparse objective is not finite";
      return false;
    }
    if (p > 0) {
      ch = total.agh;
      triangular_solve_lower(lb, false, ch);
      last_evidence_ = {total.hgh - ch.transpose() * ch, total.hgy - ch.transpose() * c, result.value};
      evidence_ready_ = true;
      if (!integrate_basis(options_.basis_prior, last_evidence_.gram, last_evidence_.projection, integral, result.failure)) {
        return false;
      }
      result.value += integral.log_likelihood_change;
      c.noalias() -= ch * integral.mean;  // Lb^-1 A G^-1 (y - H beta)
    } else {
      last_evidence_ = {MatrixXd(0, 0), VectorXd(0), result.value};
      evidence_ready_ = true;
    }
    last_lu_ = lu;
    last_lb_ = lb;
    last_c_ = c;
    last_ch_ = ch;
    last_integral_ = integral;
    if (!with_gradient) {
      result.ok = true;
      return true;
    }

    // The data term's vectors, 1 + p of them: y - H beta, then the columns of H R_A^-T.
    c_prime.resize(m, 1 + p);  // basis_weights: R_A^-T (p x p)
    c_prime.col(0) = c;
    if (p > 0) {
      basis_weights = integral.factor.transpose().triangularView<Eigen::Upper>().solve(MatrixXd::Identity(p, p));
      c_prime.rightCols(p) = ch * basis_weights;
    }
    triangular_solve_lower(lb, true, c_prime);
    b_inverse = lb;
    if (!invert_from_cholesky(b_inverse)) {
      result.failure = "inverse of I + A G^-1 A^T failed";
      return false;
    }
    b_inverse = b_inverse.selfadjointView<Eigen::Lower>();
    return true;
  };
  const bool between_ok = between_passes();
  if (!agreed(between_ok, split, result.failure)) {
    result.ok = false;
    return result;
  }
  if (!with_gradient) return result;

  // Pass 2: the weights on Kuf, contracted block by block.
  const Index inducing_rows = with_inducing_gradient ? m : 0;
  summed = sum_over_groups(pass2_size(pk, m, d, with_inducing_gradient, !vfe), own, threads, split,
                           [&](int gi, int ti, double* out_column) {
    GroupSums& sums = groups[static_cast<std::size_t>(ti)];
    BlockScratch& s = scratch[static_cast<std::size_t>(ti)];
    sums.gradient = VectorXd::Zero(pk);
    sums.inducing_gradient = MatrixXd::Zero(inducing_rows, d);
    if (!vfe) sums.aga = MatrixXd::Zero(m, m);
    sums.noise = 0.0;
    for (Index b = lay.first_block(gi); b < lay.first_block(gi + 1); ++b) {
      prepare_block(b, s);
      const Index nb = s.g.size();
      const MatrixXd& xb = s.x;
      const VectorXd inverse_g = s.g.cwiseInverse();
      MatrixXd data(nb, 1 + p);  // the vectors u, then Sigma^-1 u = (u - A^T c') / g
      data.col(0) = s.y;
      if (p > 0) {
        const MatrixXd& hb = s.h;
        data.col(0).noalias() -= hb * integral.mean;
        data.rightCols(p).noalias() = hb * basis_weights;
      }
      data.noalias() -= s.a.transpose() * c_prime;
      const MatrixXd beta = inverse_g.asDiagonal() * data;
      s.product.resize(m, nb);
      matrix_product(b_inverse, s.a, 1.0, 0.0, s.product);
      const VectorXd quad = s.a.cwiseProduct(s.product).colwise().sum().transpose();
      const VectorXd dg = 0.5 * (beta.rowwise().squaredNorm() - inverse_g + quad.cwiseProduct(inverse_g.cwiseAbs2()));
      sums.noise += dg.sum();
      VectorXd h, wk;
      if (vfe) {
        h.setConstant(nb, 0.5 / s2);
        wk.setConstant(nb, -0.5 / s2);
      } else {
        h = -dg;
        wk = dg;
      }
      s.inner = s.a * (2.0 * h).asDiagonal();
      if (!vfe) sums.aga.noalias() += s.inner * s.a.transpose() * 0.5;  // A diag(h) A^T
      s.inner -= s.product * inverse_g.asDiagonal();
      s.inner.noalias() += c_prime * beta.transpose();  // sum over the 1 + p vectors
      triangular_solve_lower(lu, true, s.inner);
      cross_kernel_gradient(kernel_, kernel_theta, inducing_, xb, s.inner, s.kernel, sums.gradient,
                            with_inducing_gradient ? &sums.inducing_gradient : nullptr);
      kernel_diagonal_gradient(kernel_, kernel_theta, xb, wk, sums.gradient);
    }
    Packer out(out_column);
    pass2(out, sums, !vfe, true);
  });
  VectorXd gradient = VectorXd::Zero(parameter_count());
  MatrixXd inducing_gradient = MatrixXd::Zero(inducing_rows, d);
  MatrixXd aha = MatrixXd::Zero(m, m);
  double noise = 0.0;
  {
    GroupSums sums;
    sums.gradient.resize(pk);
    sums.inducing_gradient.resize(inducing_rows, d);
    if (!vfe) sums.aga = MatrixXd::Zero(m, m);
    Packer in(summed.data());
    pass2(in, sums, !vfe, false);
    gradient.head(pk) = sums.gradient;
    inducing_gradient = sums.inducing_gradient;
    if (!vfe) aha = sums.aga.selfadjointView<Eigen::Lower>();
    noise = sums.noise;
  }
  if (vfe) {
    aha = 0.5 * total.aga;  // A diag(1/(2 s2)) A^T = (A A^T / s2) / 2
    aha = aha.selfadjointView<Eigen::Lower>();
    noise += (total.kff - total.qff) / (2.0 * s2 * s2);
  }
  MatrixXd wuu = 0.5 * (MatrixXd::Identity(m, m) - b_inverse) - 0.5 * c_prime * c_prime.transpose() - aha;  // c' c'^T: all 1 + p
  triangular_solve_lower(lu, true, wuu);  // Lu^-T W
  wuu.transposeInPlace();                 // W Lu^-1 (the bracket is symmetric)
  triangular_solve_lower(lu, true, wuu);  // Lu^-T W Lu^-1
  wuu = 0.5 * (wuu + wuu.transpose()).eval();
  MatrixXd uu_inducing = MatrixXd::Zero(with_inducing_gradient ? m : 0, d);
  cross_kernel_gradient(kernel_, kernel_theta, inducing_, inducing_, wuu, uu, gradient.head(pk),
                        with_inducing_gradient ? &uu_inducing : nullptr);
  if (with_inducing_gradient) inducing_gradient += 2.0 * uu_inducing;
  gradient[parameter_count() - 1] = s2 * noise;
  if (!gradient.allFinite() || !inducing_gradient.allFinite()) {
    result.failure = "sparse objective gradient is not finite";
    return result;
  }
  result.gradient = std::move(gradient);
  result.inducing_gradient = std::move(inducing_gradient);
  result.ok = true;
  return result;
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
