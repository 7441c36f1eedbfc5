// sensor_msgs/msg/JointState, decoded from its CDR serialisation (what rosbag2 stores).
//
// Layout (OMG CDR version 1, as ROS 2's middlewares write it): a 4-byte encapsulation header
// (00 00: big-endian, 00 01: little-endian, then two option bytes), then the fields in order,
// each aligned to its own size counted from the byte after the header:
//   header.stamp.sec (int32), header.stamp.nanosec (uint32), header.frame_id (string),
//   name (sequence<string>), position, velocity, effort (sequence<double>).
// A string is a uint32 byte count that includes its terminating NUL, then the bytes; a sequence
// a uint32 element count, then the elements (doubles aligned to 8 when there are any).
//
// decode_joint_state throws gpcomp::Error (bad_log) naming `where` and the byte offset for a
// truncated message, another encapsulation (XCDR2, parameter lists), counts that the bytes cannot
// hold, or a position/velocity/effort that is neither empty nor as long as name. Stateless,
// thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace gpcomp::bag {

inline constexpr const char* kJointStateType = "sensor_msgs/msg/JointState";

struct JointState {
  std::int64_t stamp_ns = 0;  // header.stamp [ns since the epoch]
  std::string frame_id;
  std::vector<std::string> name;
  std::vector<double> position, velocity, effort;  // each empty or name.size() long
};

// Decodes `cdr` into `out` (its vectors are reused, so a loop over messages does not allocate
// once they have grown).
void decode_joint_state(std::string_view cdr, const std::string& where, JointState& out);

}  // namespace gpcomp::bag
