// Differential: the CSV reader's cell-number rule against std::strtod on arbitrary bytes
// (csv_number_oracle.hpp says what agreeing means). A disagreement is a finding.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "csv_number_oracle.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view cell(reinterpret_cast<const char*>(data), size);
  const std::string disagreement = gpcomp::fuzz::csv_number_disagreement(cell);
  if (!disagreement.empty()) gpcomp::fuzz::finding("CSV number against strtod: " + disagreement);
  return 0;
}
