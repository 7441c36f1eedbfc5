#include "gpcomp/train/basis.hpp"

#include <charconv>
#include <cmath>
#include <numbers>

#include <Eigen/Cholesky>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {
using runtime::BasisEvaluator;
using runtime::BasisFamily;
using runtime::basis_family_from_name;
using runtime::basis_size;
using runtime::evaluate_basis;


BasisFamily parse_basis_family(const std::string& name) {
  const std::optional<BasisFamily> family = basis_family_from_name(name);
  if (!family) throw Error(ErrorCode::usage, "unknown basis '" + name + "' (choose one of: none, constant, linear, rbd)");
  return *family;
}

BasisPrior parse_basis_prior(const std::string& text) {
  BasisPrior prior;
  if (text == "vague") {
    prior.kind = BasisPrior::Kind::vague;
    return prior;
  }
  const std::string head = "normal:";
  if (text.rfind(head, 0) == 0) {
    const char* first = text.data() + head.size();
    const char* last = text.data() + text.size();
    double sd = 0.0;
    const auto [end, error] = std::from_chars(first, last, sd);
    if (error == std::errc() && end == last && first != last && std::isfinite(sd) && sd > 0.0) {
      prior.sd = sd;
      return prior;
    }
  }
  throw Error(ErrorCode::usage, "basis prior '" + text + "': expected 'vague' or 'normal:SD' with SD a positive number");
}

Eigen::MatrixXd basis_matrix(BasisFamily family, const Eigen::Ref<const Eigen::MatrixXd>& z) {
  const Eigen::Index p = basis_size(family, z.cols());
  Eigen::MatrixXd h(z.rows(), p);
  Eigen::VectorXd row(z.cols()), values(p);
  for (Eigen::Index i = 0; i < z.rows(); ++i) {
    row = z.row(i).transpose();
    evaluate_basis(family, row.data(), z.cols(), values.data());
    h.row(i) = values.transpose();
  }
  return h;
}

Eigen::MatrixXd basis_matrix(BasisEvaluator& evaluator, Eigen::Index p, Eigen::Index joint,
                             std::span<const Eigen::Index> columns, double target_scale,
                             const Eigen::Ref<const Eigen::MatrixXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& z) {
  if (evaluator.family() == BasisFamily::rbd ? p != static_cast<Eigen::Index>(columns.size())
                                             : p != basis_size(evaluator.family(), z.cols())) {
    throw Error(ErrorCode::bad_parameter, "basis_matrix: p does not match the basis");
  }
  Eigen::MatrixXd h(x.rows(), p);
  Eigen::VectorXd raw(x.cols()), standardised(z.cols()), values(p);
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    raw = x.row(i).transpose();
    standardised = z.row(i).transpose();
    evaluator.set_input(raw.data(), standardised.data());
    evaluator.output_basis(joint, columns, target_scale, values.data());
    h.row(i) = values.transpose();
  }
  return h;
}

void check_basis_prior(const BasisPrior& prior, Eigen::Index p, Eigen::Index n, const std::string& who) {
  if (prior.kind == BasisPrior::Kind::normal && !(prior.sd > 0.0 && std::isfinite(prior.sd))) {
    throw Error(ErrorCode::usage, "BasisPrior::sd must be positive and finite");
  }
  if (prior.kind == BasisPrior::Kind::vague && p > n) {
    throw Error(ErrorCode::too_few_rows, who + ": a vague basis prior needs at least as many rows as basis columns (" +
                                             std::to_string(p) + ")");
  }
  if (prior.kind == BasisPrior::Kind::information) {
    if (prior.precision.rows() != p || prior.precision.cols() != p || prior.information.size() != p) {
      throw Error(ErrorCode::bad_parameter, who + ": the basis prior's precision and information do not match the " +
                                                std::to_string(p) + " basis columns");
    }
    if (!prior.precision.allFinite() || Eigen::LLT<Eigen::MatrixXd>(prior.precision).info() != Eigen::Success ||
        !prior.information.allFinite()) {
      throw Error(ErrorCode::bad_parameter, who + ": the basis prior's precision is not positive definite");
    }
  }
}

bool integrate_basis(const BasisPrior& prior, const Eigen::MatrixXd& gram, const Eigen::VectorXd& projection,
                     BasisIntegral& out, std::string& failure) {
  const Eigen::Index p = gram.rows();
  Eigen::MatrixXd a = gram;
  Eigen::VectorXd c = projection;
  double constant = 0.0;
  switch (prior.kind) {
    case BasisPrior::Kind::normal:
      a.diagonal().array() += 1.0 / (prior.sd * prior.sd);
      constant = -static_cast<double>(p) * std::log(prior.sd);
      break;
    case BasisPrior::Kind::vague: constant = 0.5 * static_cast<double>(p) * std::log(2.0 * std::numbers::pi); break;
    case BasisPrior::Kind::information: {
      a += prior.precision;
      c += prior.information;
      const Eigen::LLT<Eigen::MatrixXd> own(prior.precision);
      constant = own.matrixLLT().diagonal().array().log().sum() - 0.5 * prior.information.dot(own.solve(prior.information));
      break;
    }
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(a);
  // The vague prior leaves A = H^T Sigma^-1 H alone, which must be well conditioned to trust
  // (its Cholesky diagonal's spread squared bounds the condition number from below); a proper
  // prior's precision keeps A positive definite whatever the data leave unidentified.
  const bool vague = prior.kind == BasisPrior::Kind::vague;
  if (llt.info() != Eigen::Success || !llt.matrixLLT().allFinite() ||
      (vague && !(llt.matrixLLT().diagonal().minCoeff() > 1e-6 * llt.matrixLLT().diagonal().maxCoeff()))) {
    failure = prior.kind == BasisPrior::Kind::vague
                  ? "the basis columns are (nearly) linearly dependent on these rows: H^T Ky^-1 H is singular"
                  : "H^T Ky^-1 H plus the prior's precision could not be factorised";
    return false;
  }
  out.factor = llt.matrixL();
  out.mean = llt.solve(c);
  out.log_likelihood_change = 0.5 * c.dot(out.mean) - out.factor.diagonal().array().log().sum() + constant;
  if (!std::isfinite(out.log_likelihood_change) || !out.mean.allFinite()) {
    failure = "the basis terms of the log marginal likelihood are not finite";
    return false;
  }
  return true;
}

std::vector<std::string> basis_column_names(BasisFamily family, const std::vector<std::string>& input_names) {
  std::vector<std::string> names;
  if (family == BasisFamily::none || family == BasisFamily::rbd) return names;  // rbd: the plan names them
  names.emplace_back("1");
  if (family == BasisFamily::linear) names.insert(names.end(), input_names.begin(), input_names.end());
  return names;
}

}  // namespace gpcomp::train
