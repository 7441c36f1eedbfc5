#include "gpcomp/options/series_settings.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::options {

namespace {

// The whole of `text` as a number of type T, or false.
template <class T>
bool parse_whole(const std::string& text, T& value) {
  const char* end = text.data() + text.size();
  const auto [last, error] = std::from_chars(text.data(), end, value);
  return error == std::errc() && last == end && !text.empty();
}

}  // namespace

train::TimeColumns time_columns(const SeriesSettings& s, const std::vector<std::string>& header) {
  train::TimeColumns columns;
  const bool automatic = s.time == "auto";
  if (automatic && std::find(header.begin(), header.end(), std::string(1, 't')) != header.end()) columns.time.push_back('t');
  if (!automatic && s.time != "none") columns.time = s.time;
  columns.run = s.run;
  return columns;
}

train::ThinningOptions thinning_options(const SeriesSettings& s) {
  using Mode = train::ThinningOptions::Mode;
  if (s.thin == "auto") return {Mode::automatic, 0.0};
  if (s.thin == "none") return {Mode::none, 0.0};
  double spacing = 0.0;
  if (!parse_whole(s.thin, spacing) || !(spacing > 0.0 && std::isfinite(spacing))) {
    throw Error(ErrorCode::usage, "SeriesSettings::thin must be auto, none or a spacing in seconds above 0, got '" + s.thin + "'");
  }
  return {Mode::spacing, spacing};
}

train::SeriesFitOptions to_series_fit_options(const SeriesSettings& s) {
  train::SeriesFitOptions out;
  out.thinning = thinning_options(s);
  if (s.select == "none") {
    out.select_blocks = 0;
    return out;
  }
  const std::string prefix = "blocked:";
  int blocks = 0;
  if (s.select.rfind(prefix, 0) != 0 || !parse_whole(s.select.substr(prefix.size()), blocks) || blocks < 2) {
    throw Error(ErrorCode::usage, "SeriesSettings::select must be blocked:K with K at least 2, or none, got '" + s.select + "'");
  }
  out.select_blocks = blocks;
  return out;
}

}  // namespace gpcomp::options
