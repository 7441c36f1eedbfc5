#include "gpcomp/runtime/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::runtime {

void write_file_atomically(const std::string& path_text, std::string_view contents) {
  const std::filesystem::path path(path_text);
  const std::filesystem::path directory = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  // (Built with append: GCC 12 warns falsely about `"." + std::string`, its bug 105651.)
  std::string name(".");
  name.append(path.filename().string()).append(".tmp-").append(std::to_string(::getpid()));
  const std::filesystem::path temporary = directory / name;
  const auto fail = [&](const std::string& what) {
    const std::string reason = std::strerror(errno);
    ::unlink(temporary.c_str());
    throw Error(ErrorCode::io, what + " '" + path.string() + "': " + reason);
  };

  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw Error(ErrorCode::io, "cannot create a file beside '" + path.string() + "': " + std::strerror(errno));
  for (std::size_t written = 0; written < contents.size();) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      ::close(fd);
      fail("cannot write");
    }
    written += static_cast<std::size_t>(n);
  }
  // fsync before rename, so that a crash cannot leave the new name pointing at an empty file.
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("cannot write");
  }
  if (::close(fd) != 0) fail("cannot write");
  if (::rename(temporary.c_str(), path.c_str()) != 0) fail("cannot replace");
}

}  // namespace gpcomp::runtime
