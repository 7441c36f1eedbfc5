#include "gpcomp/train/prior.hpp"

#include <charconv>
#include <cmath>
#include <numbers>
#include <vector>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/csv.hpp"

namespace gpcomp::train {

double Prior::log_density(double u) const {
  switch (kind) {
    case Kind::none:
      return 0.0;
    case Kind::log_normal: {
      const double z = (u - a) / b;
      return -0.5 * z * z - std::log(b) - 0.5 * std::log(2.0 * std::numbers::pi);
    }
    case Kind::gamma:
      return a * u - b * std::exp(u) + a * std::log(b) - std::lgamma(a);
  }
  return 0.0;
}

double Prior::log_density_derivative(double u) const {
  switch (kind) {
    case Kind::none:
      return 0.0;
    case Kind::log_normal:
      return -(u - a) / (b * b);
    case Kind::gamma:
      return a - b * std::exp(u);
  }
  return 0.0;
}

std::string Prior::describe() const {
  const auto text = [](double x) { return table::shortest_number(x); };
  switch (kind) {
    case Kind::none:
      return "none";
    case Kind::log_normal:
      return "lognormal:" + text(a) + ":" + text(b);
    case Kind::gamma:
      return "gamma:" + text(a) + ":" + text(b);
  }
  return "none";
}

Prior parse_prior(std::string_view text) {
  std::vector<std::string_view> fields;
  for (std::size_t start = 0;;) {
    const std::size_t colon = text.find(':', start);
    fields.push_back(text.substr(start, colon == std::string_view::npos ? std::string_view::npos : colon - start));
    if (colon == std::string_view::npos) break;
    start = colon + 1;
  }
  const std::string shown(text);
  const auto fail = [&](const std::string& why) -> Prior {
    throw Error(ErrorCode::bad_parameter, "bad prior '" + shown + "': " + why +
                                              " (expected lognormal:MU:SIGMA or gamma:SHAPE:RATE)");
  };
  if (fields.size() != 3) return fail("expected three ':'-separated fields");
  double values[2];
  for (int k = 0; k < 2; ++k) {
    const std::string_view f = fields[static_cast<std::size_t>(k) + 1];
    const auto result = std::from_chars(f.data(), f.data() + f.size(), values[k]);
    if (result.ec != std::errc() || result.ptr != f.data() + f.size() || !std::isfinite(values[k])) {
      return fail(std::string("'").append(f).append("' is not a number"));
    }
  }
  Prior prior;
  if (fields[0] == "lognormal") {
    prior.kind = Prior::Kind::log_normal;
    if (values[1] <= 0.0) return fail("SIGMA must be positive");
  } else if (fields[0] == "gamma") {
    prior.kind = Prior::Kind::gamma;
    if (values[0] <= 0.0 || values[1] <= 0.0) return fail("SHAPE and RATE must be positive");
  } else {
    return fail(std::string("unknown prior '").append(fields[0]).append("'"));
  }
  prior.a = values[0];
  prior.b = values[1];
  return prior;
}

}  // namespace gpcomp::train
