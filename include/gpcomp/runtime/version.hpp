// The gpcomp version, as "MAJOR.MINOR.PATCH" (the CMake project version).
#pragma once

// In gpcomp::, not gpcomp::runtime::, because every gpcomp library uses it.
namespace gpcomp {
const char* version() noexcept;
}  // namespace gpcomp
