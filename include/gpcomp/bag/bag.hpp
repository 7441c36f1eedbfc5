// The messages of a ROS 2 bag, as stored: topic, receive time and serialised bytes.
//
// A bag is what `ros2 bag record` writes: a folder with metadata.yaml and one or more storage
// files, or one storage file alone. Two storages are read:
//   - sqlite3 (.db3, the default up to ROS 2 Humble), through libsqlite3: tables `topics` and
//     `messages`, messages in order of receive time;
//   - MCAP (.mcap, the default since Iron), read per its specification (mcap.dev/spec): records
//     in the data section, chunked or not, chunks uncompressed or compressed with lz4 (frame
//     format, liblz4) or zstd (libzstd); messages in file order.
// A file's storage is told by its first bytes, not its name. Messages are not decoded here (see
// joint_state.hpp). Compressed bag files (rosbag2's compression_mode FILE or MESSAGE) are not read.
//
// Every failure throws gpcomp::Error: file_not_found, bad_log (a truncated or corrupt file, an
// unknown storage or compression, a metadata.yaml that does not parse), with the file and the
// byte offset or metadata.yaml line and column at fault. The functions are stateless and
// thread-safe; the result owns all its data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace gpcomp::bag {

struct Topic {
  std::string name;           // "/joint_states"
  std::string type;           // "sensor_msgs/msg/JointState"
  std::string serialization;  // "cdr"
  std::size_t messages = 0;   // how many the bag holds
};

struct Message {
  std::size_t topic = 0;              // index into BagMessages::topics
  std::size_t number = 0;             // 1-based, counted within its topic
  std::int64_t receive_time_ns = 0;   // when the recorder received it [ns since the epoch]
  std::size_t begin = 0, size = 0;    // its bytes in BagMessages::data
};

struct BagMessages {
  std::string source;             // the path that was read
  std::vector<Topic> topics;      // every topic of the bag, in the order first met
  std::vector<Message> messages;  // those of the selected topics, in the bag's order
  std::string data;               // the selected messages' bytes, back to back

  std::string_view bytes(const Message& message) const { return {data.data() + message.begin, message.size}; }
};

// Reads the messages of the named topics (every topic is listed in `topics`, whether selected or
// not; a selected name the bag lacks is no error here). `path`: a bag folder, a .db3 or an .mcap.
BagMessages read_bag(const std::string& path, const std::vector<std::string>& topics);

// The same for an MCAP file already in memory; `source` stands for the path in messages. For
// callers that hold the bytes, and for the fuzz target.
BagMessages parse_mcap(std::string_view bytes, const std::string& source, const std::vector<std::string>& topics);

}  // namespace gpcomp::bag
