#include "gpcomp/runtime/explicit_basis.hpp"

#include <algorithm>

namespace gpcomp {

const char* basis_family_name(BasisFamily family) noexcept {
  switch (family) {
    case BasisFamily::none: return "none";
    case BasisFamily::constant: return "constant";
    case BasisFamily::linear: return "linear";
  }
  return "none";
}

std::optional<BasisFamily> basis_family_from_name(std::string_view name) noexcept {
  for (BasisFamily f : {BasisFamily::none, BasisFamily::constant, BasisFamily::linear}) {
    if (name == basis_family_name(f)) return f;
  }
  return std::nullopt;
}

Eigen::Index basis_size(BasisFamily family, Eigen::Index input_dim) noexcept {
  switch (family) {
    case BasisFamily::none: return 0;
    case BasisFamily::constant: return 1;
    case BasisFamily::linear: return input_dim + 1;
  }
  return 0;
}

void evaluate_basis(BasisFamily family, const double* z, Eigen::Index input_dim, double* h) noexcept {
  if (family == BasisFamily::none) return;
  h[0] = 1.0;
  if (family == BasisFamily::linear) std::copy(z, z + input_dim, h + 1);
}

}  // namespace gpcomp
