// The ROS 2 bag reader's MCAP storage and the JointState table on arbitrary bytes: parse_mcap on
// the input (chunked or not, lz4 and zstd chunks), then joint_state_log on its /joint_states
// messages as gp-residual would. Every message kept must lie inside the data, and a table that
// comes out must be finite, of the right shape, with a time that increases.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_support.hpp"
#include "gpcomp/bag/bag.hpp"
#include "gpcomp/bag/joint_state_log.hpp"
#include "gpcomp/runtime/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace bag = gpcomp::bag;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  bag::BagMessages messages;
  try {
    messages = bag::parse_mcap(bytes, "fuzz.mcap", {"/joint_states"});
  } catch (const gpcomp::Error&) {
    return 0;
  }
  for (const bag::Message& m : messages.messages) {
    if (m.begin + m.size > messages.data.size() || m.topic >= messages.topics.size()) gpcomp::fuzz::finding("a message outside its data");
  }
  try {
    const bag::JointStateLog log = bag::joint_state_log(messages, bag::JointStateLogOptions{});
    const auto& t = log.table;
    if (t.cols() != static_cast<Eigen::Index>(t.column_names.size()) || t.rows() != static_cast<Eigen::Index>(t.line_numbers.size()) ||
        t.rows() == 0) {
      gpcomp::fuzz::finding("a JointState table of the wrong shape");
    }
    if (!t.values.allFinite()) gpcomp::fuzz::finding("a JointState table value not finite");
    for (Eigen::Index i = 1; i < t.rows(); ++i) {
      if (!(t.values(i, 0) > t.values(i - 1, 0))) gpcomp::fuzz::finding("a JointState table's time not increasing");
    }
  } catch (const gpcomp::Error&) {
  }
  return 0;
}
