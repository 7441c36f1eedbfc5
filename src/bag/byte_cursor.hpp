// A bounds-checked reader of fixed-width integers, floats and length-prefixed strings from a byte
// range, the one primitive of the MCAP and CDR parsers. Every read past the end throws
// gpcomp::Error (bad_log) naming `where` and the byte offset, so a truncated or corrupt input can
// never read out of bounds. Little-endian unless told otherwise (CDR's big-endian encapsulation).
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::bag::detail {

class ByteCursor {
 public:
  // `base_offset`: the offset of bytes[0] in the file, for messages.
  ByteCursor(std::string_view bytes, std::string where, std::size_t base_offset = 0)
      : bytes_(bytes), where_(std::move(where)), base_(base_offset) {}

  void set_big_endian(bool big) { big_endian_ = big; }
  std::size_t position() const { return position_; }
  std::size_t remaining() const { return bytes_.size() - position_; }
  bool at_end() const { return position_ == bytes_.size(); }
  std::size_t file_offset() const { return base_ + position_; }
  const std::string& where() const { return where_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(ErrorCode::bad_log, where_ + ": byte " + std::to_string(file_offset()) + ": " + what);
  }

  // Pads to a multiple of `alignment` counted from `origin` (CDR aligns relative to the byte after
  // its encapsulation header).
  void align(std::size_t alignment, std::size_t origin) {
    const std::size_t misaligned = (position_ - origin) % alignment;
    if (misaligned != 0) skip(alignment - misaligned, "alignment padding");
  }

  void skip(std::size_t n, const char* what) {
    need(n, what);
    position_ += n;
  }

  std::string_view take(std::size_t n, const char* what) {
    need(n, what);
    const std::string_view out = bytes_.substr(position_, n);
    position_ += n;
    return out;
  }

  std::uint8_t u8(const char* what) { return read<std::uint8_t>(what); }
  std::uint16_t u16(const char* what) { return read<std::uint16_t>(what); }
  std::uint32_t u32(const char* what) { return read<std::uint32_t>(what); }
  std::uint64_t u64(const char* what) { return read<std::uint64_t>(what); }
  std::int32_t i32(const char* what) { return static_cast<std::int32_t>(read<std::uint32_t>(what)); }
  double f64(const char* what) { return std::bit_cast<double>(read<std::uint64_t>(what)); }

  // MCAP's String: a uint32 byte count, then that many bytes.
  std::string_view prefixed_string(const char* what) { return take(u32(what), what); }

 private:
  void need(std::size_t n, const char* what) const {
    if (n > remaining()) {
      fail(std::string(what) + " needs " + std::to_string(n) + " bytes, " + std::to_string(remaining()) +
           " are left (a truncated or corrupt file)");
    }
  }

  template <class T>
  T read(const char* what) {
    need(sizeof(T), what);
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, bytes_.data() + position_, sizeof(T));
    position_ += sizeof(T);
    T value = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      const std::size_t byte = big_endian_ ? sizeof(T) - 1 - i : i;
      value |= static_cast<T>(static_cast<T>(raw[byte]) << (8 * i));
    }
    return value;
  }

  std::string_view bytes_;
  std::string where_;
  std::size_t base_ = 0;
  std::size_t position_ = 0;
  bool big_endian_ = false;
};

}  // namespace gpcomp::bag::detail
