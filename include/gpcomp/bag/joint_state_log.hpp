// A robot log out of a ROS 2 bag's sensor_msgs/msg/JointState messages: the table of joint
// positions, velocities and efforts that gp-residual reads, with joints found by name.
//
// Columns: "t" [s] from the first row, then q_<joint>, dq_<joint> (only when every joint has
// velocities) and tau_<joint> (the effort) for each joint, joint by joint within a quantity.
// Joints: those asked for (a URDF chain's, in its order), or else every joint with positions,
// in the order first met. Joints of the messages not asked for are listed, not used.
//
// Time: the message's header stamp (the default: when the controller sampled) or the recorder's
// receive time. Either must increase strictly within a topic: a repeat or a step back is an error.
//
// Several topics (position and effort published apart): each quantity of a joint comes from the
// first topic, in the order given, whose messages carry it. The rows are the times of the first
// joint's positions; every other column is taken at those times, exactly where its own times
// match (the usual case: one controller stamps both), else linearly interpolated between its
// neighbours, unless they are more than twice its median step apart (a gap, refused); rows
// outside a column's time range are left out.
//
// Errors (gpcomp::Error), each naming "<bag>:<topic>:<message number>" where a message is at
// fault: usage (no topic, or one twice), missing_column (a topic the bag lacks, listing those it
// has; a joint without positions, listing the joints there; one without efforts, naming the
// topics read), bad_log (a topic of another type or serialisation, a message that does not
// decode, a joint twice in one message), bad_time (a repeated or backwards time, a gap that
// interpolation would bridge), non_finite (a NaN or infinite value of a joint in use),
// too_few_rows (no rows). Stateless, thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "gpcomp/bag/bag.hpp"
#include "gpcomp/table/csv.hpp"

namespace gpcomp::bag {

inline constexpr const char* kTimeColumn = "t";

enum class TimeSource { header, receive };
const char* time_source_name(TimeSource source) noexcept;  // "header", "receive"
// Throws gpcomp::Error (usage) for anything but "header" or "receive".
TimeSource time_source_from_name(const std::string& name);

struct JointStateLogOptions {
  std::vector<std::string> topics{"/joint_states"};
  TimeSource time = TimeSource::header;
  std::vector<std::string> joints;  // empty: every joint with positions
};

struct JointStateLog {
  // The columns above. path is "<bag>:<topic>" of the rows' topic and line_numbers the rows'
  // message numbers within it, so that errors about a row (gp-residual's) name the message.
  table::CsvColumns table;
  std::vector<std::string> joints;        // in column order
  std::vector<std::string> other_joints;  // in the messages, not asked for
  bool velocity = false;                  // whether dq_ columns are there
  std::int64_t start_ns = 0;              // the time of t = 0 [ns since the epoch]
  std::vector<Topic> topics;              // every topic of the bag
};

JointStateLog joint_state_log(const BagMessages& bag, const JointStateLogOptions& options);

// read_bag, then joint_state_log.
JointStateLog read_joint_state_log(const std::string& path, const JointStateLogOptions& options);

// The named columns of the log (e.g. a ResidualLogOptions' required_columns), in that order, as
// a CSV reader would have returned them. Throws missing_column naming the log's columns.
table::CsvColumns select_columns(const JointStateLog& log, const std::vector<std::string>& names);

}  // namespace gpcomp::bag
