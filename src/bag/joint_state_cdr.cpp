#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "byte_cursor.hpp"
#include "gpcomp/bag/joint_state.hpp"

namespace gpcomp::bag {
namespace {

constexpr std::size_t kOrigin = 4;  // alignment counts from the byte after the encapsulation

void read_string(detail::ByteCursor& in, const char* what, std::string& out) {
  in.align(4, kOrigin);
  const std::uint32_t length = in.u32(what);
  const std::string_view bytes = in.take(length, what);
  // The count includes the NUL; a count of 0 (some writers' empty string) is taken as "".
  if (length > 0 && bytes.back() != '\0') in.fail(std::string(what) + " does not end in its NUL byte");
  out.assign(bytes.data(), length > 0 ? length - 1 : 0);
}

void read_doubles(detail::ByteCursor& in, const char* what, std::size_t names, std::vector<double>& out) {
  in.align(4, kOrigin);
  const std::uint32_t count = in.u32(what);
  if (count != 0 && count != names) {
    in.fail(std::string(what) + " has " + std::to_string(count) + " values for " + std::to_string(names) + " names");
  }
  out.resize(count);
  if (count == 0) return;
  in.align(8, kOrigin);
  if (in.remaining() / 8 < count) in.fail(std::string(what) + ": " + std::to_string(count) + " values do not fit in the message");
  for (double& value : out) value = in.f64(what);
}

}  // namespace

void decode_joint_state(std::string_view cdr, const std::string& where, JointState& out) {
  detail::ByteCursor in(cdr, where);
  const std::uint8_t representation_high = in.u8("encapsulation");
  const std::uint8_t representation_low = in.u8("encapsulation");
  in.skip(2, "encapsulation options");
  if (representation_high != 0 || representation_low > 1) {
    in.fail("encapsulation " + std::to_string(representation_high) + "," + std::to_string(representation_low) +
            ": only plain CDR (0,0 big-endian; 0,1 little-endian) is read, not XCDR2 or parameter lists");
  }
  in.set_big_endian(representation_low == 0);

  const std::int32_t sec = in.i32("header.stamp.sec");
  const std::uint32_t nanosec = in.u32("header.stamp.nanosec");
  if (nanosec >= 1000000000u) in.fail("header.stamp.nanosec " + std::to_string(nanosec) + " is not below 1e9");
  out.stamp_ns = static_cast<std::int64_t>(sec) * 1000000000 + nanosec;
  read_string(in, "header.frame_id", out.frame_id);

  in.align(4, kOrigin);
  const std::uint32_t names = in.u32("name count");
  // Each string needs at least its 4-byte count: a larger claim is corruption, not a reason to allocate.
  if (in.remaining() / 4 < names) in.fail("name: " + std::to_string(names) + " names do not fit in the message");
  out.name.resize(names);
  for (std::string& name : out.name) read_string(in, "name", name);
  read_doubles(in, "position", names, out.position);
  read_doubles(in, "velocity", names, out.velocity);
  read_doubles(in, "effort", names, out.effort);
}

}  // namespace gpcomp::bag
