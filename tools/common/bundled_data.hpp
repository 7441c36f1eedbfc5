// Where the tools find the bundled pendulum dataset, their default input: in the source tree, else
// where `cmake --install` put it. The two directories come from the tool's CMakeLists.txt.
#pragma once

#include <filesystem>
#include <string>

namespace gpcomp::tools {

inline std::string default_dataset() {
  for (const char* candidate : {GPCOMP_SOURCE_DATASET_DIR "/pendulum.csv", GPCOMP_INSTALLED_DATASET_DIR "/pendulum.csv"}) {
    if (std::filesystem::exists(candidate)) return candidate;
  }
  return "datasets/pendulum.csv";
}

}  // namespace gpcomp::tools
