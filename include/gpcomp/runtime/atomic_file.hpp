// Writing a file so that readers see either the old file or the complete new one.
#pragma once

#include <string>
#include <string_view>

namespace gpcomp::runtime {

// Writes `contents` to a temporary file beside `path`, fsyncs it and renames it over `path`. On
// any failure the temporary file is removed, an existing `path` is left as it was, and
// gpcomp::Error(io) names the file and the system's reason.
void write_file_atomically(const std::string& path, std::string_view contents);

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::write_file_atomically;
}  // namespace gpcomp
#endif
