// What the fuzz targets share. A target calls its parser on the input and catches gpcomp::Error,
// the parsers' one way to refuse input; anything else that leaves the parser ends the run. A
// broken invariant that is no crash by itself (a round trip that differs, say) calls finding(),
// which aborts so that libFuzzer keeps the input.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

namespace gpcomp::fuzz {

[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what.c_str());
  std::abort();
}

}  // namespace gpcomp::fuzz
