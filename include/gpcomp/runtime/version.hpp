// The gpcomp version, as "MAJOR.MINOR.PATCH" (the CMake project version).
#pragma once

namespace gpcomp {
const char* version() noexcept;
}  // namespace gpcomp
