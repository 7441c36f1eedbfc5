#include "gpcomp/runtime/version.hpp"

namespace gpcomp {
const char* version() noexcept { return GPCOMP_VERSION; }
}  // namespace gpcomp
