// Model files as JSON text (version 1 to 3): see fuzz_model.hpp.
#include "fuzz_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return gpcomp::fuzz::fuzz_model_file(data, size, gpcomp::runtime::ModelEncoding::json);
}
