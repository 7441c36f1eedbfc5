// The text forms of the fit flags' values, as to_fit_options (fit_flags.hpp) parses them:
//   --bounds name=lo:hi,...            natural units, 0 < lo < hi
//   --prior  name=spec,...             spec as gpcomp::train::parse_prior reads it
//   --init   name=value,...            or else the path of a JSON file {"name": value, ...}, whose
//                                      text parse_init_json reads
// Every failure throws gpcomp::Error naming the flag. Header-only, so that the fuzz target
// (fuzz/fuzz_fit_flags.cpp) needs nothing else of the tools.
#pragma once

#include <cmath>
#include <exception>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/kernel.hpp"
#include "gpcomp/train/prior.hpp"

namespace gpcomp::tools {
namespace detail {

// "name=value,name=value" -> pairs; names are GP parameter names, which contain no ',' or '='.
inline std::vector<std::pair<std::string, std::string>> split_assignments(const std::string& text, const char* flag) {
  std::vector<std::pair<std::string, std::string>> pairs;
  std::stringstream items(text);
  for (std::string item; std::getline(items, item, ',');) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
      throw Error(ErrorCode::usage, std::string(flag) + ": expected name=value, got '" + item + "'");
    }
    pairs.emplace_back(item.substr(0, eq), item.substr(eq + 1));
  }
  return pairs;
}

inline double parse_number(const std::string& text, const std::string& what) {
  double value = 0.0;
  std::size_t used = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(value)) throw Error(ErrorCode::bad_parameter, what + ": '" + text + "' is not a number");
  return value;
}

}  // namespace detail

inline std::map<std::string, ParameterBounds> parse_bounds(const std::string& text) {
  std::map<std::string, ParameterBounds> bounds;
  for (const auto& [name, range] : detail::split_assignments(text, "--bounds")) {
    const std::size_t colon = range.find(':');
    if (colon == std::string::npos) throw Error(ErrorCode::bad_parameter, "--bounds " + name + ": expected lo:hi, got '" + range + "'");
    const double lo = detail::parse_number(range.substr(0, colon), "--bounds " + name);
    const double hi = detail::parse_number(range.substr(colon + 1), "--bounds " + name);
    if (!(lo > 0.0 && hi > lo)) throw Error(ErrorCode::bad_parameter, "--bounds " + name + ": need 0 < lo < hi, got " + range);
    bounds[name] = {lo, hi};
  }
  return bounds;
}

inline std::map<std::string, train::Prior> parse_priors(const std::string& text) {
  std::map<std::string, train::Prior> priors;
  for (const auto& [name, spec] : detail::split_assignments(text, "--prior")) {
    try {
      priors[name] = train::parse_prior(spec);
    } catch (const Error& e) {
      throw Error(e.code(), "--prior " + name + ": " + e.what());
    }
  }
  return priors;
}

inline std::map<std::string, double> parse_init_json(std::string_view text, const std::string& source) {
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number like 1e999
    throw Error(ErrorCode::bad_parameter, "--init " + source + ": not valid JSON (" + e.what() + ")");
  }
  if (!document.is_object()) throw Error(ErrorCode::bad_parameter, "--init " + source + ": expected an object {\"name\": value}");
  std::map<std::string, double> values;
  for (const auto& [name, value] : document.items()) {
    if (!value.is_number()) throw Error(ErrorCode::bad_parameter, "--init " + source + ": '" + name + "' is not a number");
    values[name] = value.get<double>();
  }
  return values;
}

inline std::map<std::string, double> parse_init(const std::string& text) {
  std::map<std::string, double> values;
  if (text.find('=') != std::string::npos) {
    for (const auto& [name, value] : detail::split_assignments(text, "--init")) values[name] = detail::parse_number(value, "--init " + name);
    return values;
  }
  std::ifstream in(text, std::ios::binary);
  if (!in) throw Error(ErrorCode::file_not_found, "--init " + text + ": cannot open file");
  const std::string contents{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  return parse_init_json(contents, text);
}

}  // namespace gpcomp::tools
