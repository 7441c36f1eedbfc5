// The kernel-spec grammar (gpcomp/runtime/kernel.hpp): the first byte picks the input dimension
// (1 to 8), the rest is the spec. A spec that parses must parse again from its canonical form,
// to the same canonical form and parameter names.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_support.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/kernel.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int input_dim = 1 + data[0] % 8;
  const std::string_view spec(reinterpret_cast<const char*>(data) + 1, size - 1);
  gpcomp::runtime::Kernel kernel;
  try {
    kernel = gpcomp::runtime::Kernel::parse(spec, input_dim);
  } catch (const gpcomp::Error&) {
    return 0;
  }
  gpcomp::runtime::Kernel again;
  try {
    again = gpcomp::runtime::Kernel::parse(kernel.spec(), input_dim);
  } catch (const gpcomp::Error& e) {
    gpcomp::fuzz::finding(std::string("canonical spec does not parse: ") + e.what());
  }
  if (again.spec() != kernel.spec() || again.parameter_names() != kernel.parameter_names()) {
    gpcomp::fuzz::finding("canonical spec '" + kernel.spec() + "' parses to '" + again.spec() + "'");
  }
  if (kernel.default_bounds().size() != static_cast<std::size_t>(kernel.parameter_count())) {
    gpcomp::fuzz::finding("default bounds do not match the parameters");
  }
  return 0;
}
