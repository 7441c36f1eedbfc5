// The text of the bounds, prior and initial-value settings (gpcomp/options/parameter_values.hpp),
// as gp-fit's --bounds, --prior and --init and the Python keywords pass it, and the prior grammar
// (gpcomp/train/prior.hpp). The first byte picks the parser, the rest is its text. A prior that
// parses must read back the same from its describe() form.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "gpcomp/options/parameter_values.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/prior.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch (data[0] % 5) {
      case 0:
        gpcomp::options::parse_bounds(text);
        break;
      case 1:
        gpcomp::options::parse_priors(text);
        break;
      case 2:
        // Without '=' parse_initial_values opens a file of that name: not what a fuzzer should do.
        if (text.find('=') != std::string::npos) gpcomp::options::parse_initial_values(text);
        break;
      case 3:
        gpcomp::options::parse_initial_values_json(text, "fuzz.json");
        break;
      default: {
        const gpcomp::train::Prior prior = gpcomp::train::parse_prior(text);
        const gpcomp::train::Prior again = gpcomp::train::parse_prior(prior.describe());
        if (again.kind != prior.kind || again.a != prior.a || again.b != prior.b) {
          gpcomp::fuzz::finding("prior '" + text + "' reads back from '" + prior.describe() + "' differently");
        }
      }
    }
  } catch (const gpcomp::Error&) {
  }
  return 0;
}
