#include "gpcomp/options/parameter_values.hpp"

#include <cmath>
#include <exception>
#include <fstream>
#include <iterator>
#include <sstream>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::options {
using runtime::ParameterBounds;

namespace {

// "name=value,name=value" -> pairs.
std::vector<std::pair<std::string, std::string>> split_assignments(const std::string& text, const char* field) {
  std::vector<std::pair<std::string, std::string>> pairs;
  std::stringstream items(text);
  for (std::string item; std::getline(items, item, ',');) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
      throw Error(ErrorCode::usage, std::string(field) + ": expected name=value, got '" + item + "'");
    }
    pairs.emplace_back(item.substr(0, eq), item.substr(eq + 1));
  }
  return pairs;
}

double parse_number(const std::string& text, const std::string& what) {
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

constexpr const char* kBounds = "FitSettings::bounds";
constexpr const char* kPriors = "FitSettings::prior";
constexpr const char* kInit = "FitSettings::init";

}  // namespace

std::map<std::string, ParameterBounds> parse_bounds(const std::string& text) {
  std::map<std::string, ParameterBounds> bounds;
  for (const auto& [name, range] : split_assignments(text, kBounds)) {
    const std::string what = std::string(kBounds) + " " + name;
    const std::size_t colon = range.find(':');
    if (colon == std::string::npos) throw Error(ErrorCode::bad_parameter, what + ": expected lo:hi, got '" + range + "'");
    const double lo = parse_number(range.substr(0, colon), what);
    const double hi = parse_number(range.substr(colon + 1), what);
    if (!(lo > 0.0 && hi > lo)) throw Error(ErrorCode::bad_parameter, what + ": need 0 < lo < hi, got " + range);
    bounds[name] = {lo, hi};
  }
  return bounds;
}

std::map<std::string, train::Prior> parse_priors(const std::string& text) {
  std::map<std::string, train::Prior> priors;
  for (const auto& [name, spec] : split_assignments(text, kPriors)) {
    try {
      priors[name] = train::parse_prior(spec);
    } catch (const Error& e) {
      throw Error(e.code(), std::string(kPriors) + " " + name + ": " + e.what());
    }
  }
  return priors;
}

std::map<std::string, double> parse_initial_values_json(std::string_view text, const std::string& source) {
  const std::string what = std::string(kInit) + " " + source;
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number like 1e999
    throw Error(ErrorCode::bad_parameter, what + ": not valid JSON (" + e.what() + ")");
  }
  if (!document.is_object()) throw Error(ErrorCode::bad_parameter, what + ": expected an object {\"name\": value}");
  std::map<std::string, double> values;
  for (const auto& [name, value] : document.items()) {
    if (!value.is_number()) throw Error(ErrorCode::bad_parameter, what + ": '" + name + "' is not a number");
    values[name] = value.get<double>();
  }
  return values;
}

std::map<std::string, double> parse_initial_values(const std::string& text) {
  std::map<std::string, double> values;
  if (text.find('=') != std::string::npos) {
    for (const auto& [name, value] : split_assignments(text, kInit)) {
      values[name] = parse_number(value, std::string(kInit) + " " + name);
    }
    return values;
  }
  std::ifstream in(text, std::ios::binary);
  if (!in) throw Error(ErrorCode::file_not_found, std::string(kInit) + " " + text + ": cannot open file");
  const std::string contents{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  return parse_initial_values_json(contents, text);
}

}  // namespace gpcomp::options
