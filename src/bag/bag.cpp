// read_bag: a bag folder (metadata.yaml names its storage files) or one storage file, told apart
// by its first bytes.
#include "gpcomp/bag/bag.hpp"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "bag_builder.hpp"
#include "gpcomp/runtime/error.hpp"

namespace gpcomp::bag {
namespace {

namespace fs = std::filesystem;

std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(ErrorCode::file_not_found, path + ": cannot open the bag file");
  std::string bytes(static_cast<std::size_t>(in.tellg()), '\0');
  in.seekg(0);
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!in) throw Error(ErrorCode::file_not_found, path + ": cannot read the bag file");
  return bytes;
}

void read_storage_file(const std::string& path, detail::BagBuilder& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::file_not_found, path + ": cannot open the bag file");
  char head[16] = {};
  in.read(head, sizeof head);
  const std::string_view first(head, static_cast<std::size_t>(in.gcount()));
  in.close();
  if (first.substr(0, 5) == "\x89MCAP") {
    const std::string bytes = read_whole_file(path);
    detail::read_mcap(bytes, path, out);
  } else if (first == std::string_view("SQLite format 3\0", 16)) {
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
    std::vector<std::string> out;
    for (const YAML::Node& file : files) out.push_back((folder / file.as<std::string>()).string());
    return out;
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::bad_log, yaml_place(metadata, e.mark) + ": " + e.msg);
  }
}

}  // namespace

BagMessages read_bag(const std::string& path, const std::vector<std::string>& topics) {
  detail::BagBuilder builder(path, topics);
  std::error_code error;
  if (fs::is_directory(path, error)) {
    for (const std::string& file : storage_files(path)) read_storage_file(file, builder);
  } else {
    read_storage_file(path, builder);
  }
  return builder.finish();
}

}  // namespace gpcomp::bag
