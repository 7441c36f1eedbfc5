// Explicit basis functions h(z) of the semi-parametric GP (Rasmussen & Williams sec. 2.7),
//   y = h(z)^T beta + f(z) + noise,
// on the model's standardised inputs z (d of them). The one definition of each family, used by
// the trainer to build H and by the predictor at run time:
//   none       p = 0
//   constant   h(z) = [1]                    p = 1
//   linear     h(z) = [1, z_1, ..., z_d]     p = d + 1
#pragma once

#include <optional>
#include <string_view>

#include <Eigen/Core>

namespace gpcomp {

enum class BasisFamily { none, constant, linear };

const char* basis_family_name(BasisFamily family) noexcept;
// nullopt for any name but "none", "constant", "linear".
std::optional<BasisFamily> basis_family_from_name(std::string_view name) noexcept;

// p, the number of basis columns for d inputs.
Eigen::Index basis_size(BasisFamily family, Eigen::Index input_dim) noexcept;

// h(z) into h[0 .. p): no allocation.
void evaluate_basis(BasisFamily family, const double* z, Eigen::Index input_dim, double* h) noexcept;

}  // namespace gpcomp
