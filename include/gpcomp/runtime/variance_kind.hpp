// Which variance a prediction gives: of the latent function f, or of a new noisy observation
// y = f + noise (the one to score against measured data).
#pragma once

#include <optional>
#include <string_view>

namespace gpcomp::runtime {

enum class VarianceKind { latent, observation };

// "latent", "observation"; from_name gives nullopt for any other name.
constexpr const char* variance_kind_name(VarianceKind kind) noexcept {
  return kind == VarianceKind::latent ? "latent" : "observation";
}
inline std::optional<VarianceKind> variance_kind_from_name(std::string_view name) {
  if (name == "latent") return VarianceKind::latent;
  if (name == "observation") return VarianceKind::observation;
  return std::nullopt;
}

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::VarianceKind;
using runtime::variance_kind_name;
using runtime::variance_kind_from_name;
}  // namespace gpcomp
#endif
