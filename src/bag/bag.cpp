// read_bag: a bag folder (metadata.yaml names its storage files) or one storage file, told apart
// by its first bytes.
#include "gpcomp/bag/bag.hpp"

#include <filesystem>
#include <new>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include "bag_builder.hpp"
#include "gpcomp/runtime/error.hpp"

namespace gpcomp::bag {
namespace {

namespace fs = std::filesystem;

// An MCAP file mapped read-only: bags can be many gigabytes of camera topics, of which only
// the joint messages are copied out.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw Error(ErrorCode::file_not_found, path + ": cannot open the bag file");
    struct stat info {};
    if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
      ::close(fd);
      throw Error(ErrorCode::bad_log, path + ": not a regular file");
    }
    size_ = static_cast<std::size_t>(info.st_size);
    if (size_ > 0) {
      data_ = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
      if (data_ == MAP_FAILED) {
        ::close(fd);
        throw Error(ErrorCode::file_not_found, path + ": cannot map the bag file into memory");
      }
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (size_ > 0) ::munmap(data_, size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view bytes() const { return size_ > 0 ? std::string_view(static_cast<const char*>(data_), size_) : std::string_view(); }

 private:
  void* data_ = nullptr;
  std::size_t size_ = 0;
};

// The file is mapped once; its first bytes tell the storage (sqlite3 reads it by path).
void read_storage_file(const std::string& path, detail::BagBuilder& out) {
  const MappedFile file(path);
  const std::string_view bytes = file.bytes();
  if (bytes.substr(0, 5) == "\x89MCAP") {
    detail::read_mcap(bytes, path, out);
  } else if (bytes.substr(0, 16) == std::string_view("SQLite format 3\0", 16)) {
    detail::read_sqlite(path, out);
  } else {
    throw Error(ErrorCode::bad_log, path + ": neither an MCAP nor a sqlite3 file (rosbag2's two storages); its first bytes are "
                                           "neither's magic");
  }
}

std::string yaml_place(const std::string& path, const YAML::Mark& mark) {
  return path + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

// The storage files metadata.yaml lists, in order, as paths beside it.
std::vector<std::string> storage_files(const fs::path& folder) {
  const std::string metadata = (folder / "metadata.yaml").string();
  if (!fs::exists(metadata)) {
    throw Error(ErrorCode::file_not_found, folder.string() + ": a folder without metadata.yaml is not a ROS 2 bag");
  }
  try {
    const YAML::Node root = YAML::LoadFile(metadata);
    const YAML::Node info = root["rosbag2_bagfile_information"];
    if (!info) throw Error(ErrorCode::bad_log, metadata + ": no rosbag2_bagfile_information (not a ROS 2 bag's metadata)");
    if (const YAML::Node mode = info["compression_mode"]; mode && !mode.as<std::string>().empty() && mode.as<std::string>() != "NONE") {
      throw Error(ErrorCode::bad_log, yaml_place(metadata, mode.Mark()) + ": compression_mode " + mode.as<std::string>() +
                                          " is not read: decompress the bag first (ros2 bag convert)");
    }
    const YAML::Node files = info["relative_file_paths"];
    if (!files || !files.IsSequence() || files.size() == 0) {
      throw Error(ErrorCode::bad_log, yaml_place(metadata, info.Mark()) + ": expected relative_file_paths, a list of the bag's files");
    }
    // Before version 4 (Dashing, Eloquent) the paths begin with the bag folder's own name.
    const YAML::Node version = info["version"];
    const fs::path base = version && version.as<int>() < 4 ? folder.parent_path() : folder;
    std::vector<std::string> out;
    for (const YAML::Node& file : files) out.push_back((base / file.as<std::string>()).string());
    return out;
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::bad_log, yaml_place(metadata, e.mark) + ": " + e.msg);
  }
}

}  // namespace

BagMessages read_bag(const std::string& path, const std::vector<std::string>& topics) {
  detail::BagBuilder builder(path, topics);
  try {
    std::error_code error;
    if (fs::is_directory(path, error)) {
      for (const std::string& file : storage_files(path)) read_storage_file(file, builder);
    } else {
      read_storage_file(path, builder);
    }
  } catch (const std::bad_alloc&) {
    throw Error(ErrorCode::bad_log, path + ": out of memory reading the bag's messages");
  }
  return builder.finish();
}

}  // namespace gpcomp::bag
