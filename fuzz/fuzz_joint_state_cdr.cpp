// sensor_msgs/msg/JointState's CDR decoder on arbitrary bytes: it refuses them with gpcomp::Error
// or decodes arrays that are each empty or as long as the names.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_support.hpp"
#include "gpcomp/bag/joint_state.hpp"
#include "gpcomp/runtime/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  gpcomp::bag::JointState m;
  try {
    gpcomp::bag::decode_joint_state(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz", m);
  } catch (const gpcomp::Error&) {
    return 0;
  }
  for (const auto* values : {&m.position, &m.velocity, &m.effort}) {
    if (!values->empty() && values->size() != m.name.size()) gpcomp::fuzz::finding("JointState arrays and names of other lengths");
  }
  return 0;
}
