// The CSV cell-number rule (gpcomp::table::parse_csv_number) against an independent reader,
// std::strtod in the "C" locale (the default: nothing in gpcomp calls setlocale), on any bytes.
// Shared by the differential fuzz target (fuzz_csv_number.cpp) and the unit test that runs 10^6
// random cases (tests/test_csv.cpp).
//
// The two must agree: a cell the CSV reader accepts is one strtod reads whole, to a finite
// double with the same bits; a cell it calls non_finite is one strtod reads whole to an infinity
// or a NaN; a cell it calls not_a_number is one strtod does not read whole, or one of the forms
// the CSV grammar leaves out on purpose: hexadecimal floats ("0x1p3"), and leading white space
// other than the spaces and tabs the reader trims (strtod skips '\n', '\v', '\f', '\r' too).
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "gpcomp/table/csv.hpp"

namespace gpcomp::fuzz {

struct StrtodReading {
  bool whole = false;    // strtod consumed every byte of the trimmed cell
  bool excluded = false;  // a form strtod takes that the CSV grammar refuses on purpose
  double value = 0.0;
};

inline StrtodReading read_with_strtod(std::string_view cell) {
  auto blank = [](char c) { return c == ' ' || c == '\t'; };
  while (!cell.empty() && blank(cell.front())) cell.remove_prefix(1);
  while (!cell.empty() && blank(cell.back())) cell.remove_suffix(1);
  StrtodReading reading;
  if (cell.empty() || cell.find('\0') != std::string_view::npos) return reading;  // strtod would stop at a NUL
  const std::string text(cell);  // NUL-terminated for strtod
  char* end = nullptr;
  errno = 0;
  reading.value = std::strtod(text.c_str(), &end);
  reading.whole = end == text.c_str() + text.size();
  const std::size_t sign = (text[0] == '+' || text[0] == '-') ? 1 : 0;
  const bool hexadecimal = text.size() > sign + 1 && text[sign] == '0' && (text[sign + 1] == 'x' || text[sign + 1] == 'X');
  const bool leading_space = std::strchr("\n\v\f\r", text[0]) != nullptr;
  reading.excluded = hexadecimal || leading_space;
  return reading;
}

// Empty when the CSV reader and strtod agree on `cell`; otherwise what differs.
inline std::string csv_number_disagreement(std::string_view cell) {
  double value = 0.0;
  const table::CsvNumber verdict = table::parse_csv_number(cell, value);
  const StrtodReading strtod = read_with_strtod(cell);
  const bool strtod_finite = strtod.whole && std::isfinite(strtod.value);
  switch (verdict) {
    case table::CsvNumber::ok:
      if (!strtod.whole) return "accepted a cell strtod does not read whole";
      if (!std::isfinite(strtod.value)) return "accepted a cell strtod reads as not finite";
      if (std::memcmp(&value, &strtod.value, sizeof value) != 0) return "a different double from strtod's";
      return {};
    case table::CsvNumber::non_finite:
      if (!strtod.whole) return "called non-finite a cell strtod does not read whole";
      if (strtod_finite) return "called non-finite a cell strtod reads as a finite double";
      return {};
    case table::CsvNumber::not_a_number:
      if (strtod.whole && !strtod.excluded) return "refused as no number a cell strtod reads whole";
      return {};
  }
  return "an unknown verdict";
}

}  // namespace gpcomp::fuzz
