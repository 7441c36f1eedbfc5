#include "gpcomp/runtime/explicit_basis.hpp"

#include <algorithm>

namespace gpcomp::runtime {

const char* basis_family_name(BasisFamily family) noexcept {
  switch (family) {
    case BasisFamily::none: return "none";
    case BasisFamily::constant: return "constant";
    case BasisFamily::linear: return "linear";
    case BasisFamily::rbd: return "rbd";
  }
  return "none";
}

std::optional<BasisFamily> basis_family_from_name(std::string_view name) noexcept {
  for (BasisFamily f : {BasisFamily::none, BasisFamily::constant, BasisFamily::linear, BasisFamily::rbd}) {
    if (name == basis_family_name(f)) return f;
  }
  return std::nullopt;
}

Eigen::Index basis_size(BasisFamily family, Eigen::Index input_dim) noexcept {
  switch (family) {
    case BasisFamily::none: return 0;
    case BasisFamily::constant: return 1;
    case BasisFamily::linear: return input_dim + 1;
    case BasisFamily::rbd: return 0;
  }
  return 0;
}

void evaluate_basis(BasisFamily family, const double* z, Eigen::Index input_dim, double* h) noexcept {
  if (family == BasisFamily::none || family == BasisFamily::rbd) return;
  h[0] = 1.0;
  if (family == BasisFamily::linear) std::copy(z, z + input_dim, h + 1);
}

BasisEvaluator::BasisEvaluator(BasisFamily family, const RigidBodyBasis* rigid_body, Eigen::Index input_dim)
    : family_(family), rigid_body_(family == BasisFamily::rbd ? rigid_body : nullptr), input_dim_(input_dim) {
  if (rigid_body_ != nullptr) {
    regressor_.emplace(rigid_body_->chain);
    const Eigen::Index n = regressor_->dof();
    q_.resize(n);
    dq_.resize(n);
    ddq_.resize(n);
  }
}

void BasisEvaluator::set_input(const double* x, const double* z) noexcept {
  z_ = z;
  if (rigid_body_ == nullptr) return;
  const RigidBodyBasis& b = *rigid_body_;
  for (Eigen::Index i = 0; i < q_.size(); ++i) {
    const auto at = static_cast<std::size_t>(i);
    q_[i] = x[b.q_inputs[at]];
    dq_[i] = x[b.dq_inputs[at]];
    ddq_[i] = x[b.ddq_inputs[at]];
  }
  regressor_->evaluate(q_.data(), dq_.data(), ddq_.data(), b.coulomb_velocity.data());
}

void BasisEvaluator::output_basis(Eigen::Index joint, std::span<const Eigen::Index> columns, double target_scale,
                                  double* h) const noexcept {
  if (rigid_body_ == nullptr) {
    evaluate_basis(family_, z_, input_dim_, h);
    return;
  }
  const Eigen::MatrixXd& y = regressor_->matrix();
  for (std::size_t k = 0; k < columns.size(); ++k) {
    const auto c = static_cast<std::size_t>(columns[k]);
    h[k] = y(joint, rigid_body_->columns[c]) / (rigid_body_->column_scale[columns[k]] * target_scale);
  }
}

}  // namespace gpcomp::runtime
