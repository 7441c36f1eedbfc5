// The CSV reader (gpcomp/table/csv.hpp) on arbitrary text: the header, then all the header's
// columns, then every other one, then a column that is not there. Rows must come out with one
// increasing line number each.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/csv.hpp"

namespace {

void columns(std::string_view text, const std::vector<std::string>& names, std::size_t min_rows) {
  try {
    const gpcomp::table::CsvColumns c = gpcomp::table::parse_csv_columns(text, "fuzz.csv", names, min_rows);
    if (c.values.cols() != static_cast<Eigen::Index>(names.size()) ||
        c.values.rows() != static_cast<Eigen::Index>(c.line_numbers.size()) || c.line_numbers.size() < min_rows) {
      gpcomp::fuzz::finding("CSV columns of the wrong shape");
    }
    for (std::size_t i = 1; i < c.line_numbers.size(); ++i) {
      if (c.line_numbers[i] <= c.line_numbers[i - 1]) gpcomp::fuzz::finding("CSV line numbers not increasing");
    }
    if (!c.values.allFinite()) gpcomp::fuzz::finding("CSV value not finite");
  } catch (const gpcomp::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> header;
  try {
    header = gpcomp::table::parse_csv_header(text, "fuzz.csv");
  } catch (const gpcomp::Error&) {
    return 0;
  }
  columns(text, header, 0);
  std::vector<std::string> every_other;
  for (std::size_t j = 0; j < header.size(); j += 2) every_other.push_back(header[j]);
  columns(text, every_other, 1);
  columns(text, {"no such column"}, 0);
  return 0;
}
