// SHA-256 (FIPS 180-4), for the model file's checksum and the dataset fingerprint in provenance.
// None of the project's dependencies provides a hash, and the runtime must verify checksums
// without pulling in a crypto library, so this small implementation lives here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace gpcomp::runtime {

// Incremental hasher: update() any number of times, then hex_digest() once. On x86-64 CPUs with
// the SHA extensions (SHA-NI) the compression runs on them, about ten times faster (a model
// file's checksum covers megabytes); `portable` forces the plain C++ rounds (tests compare both).
class Sha256 {
 public:
  enum class Implementation { fastest, portable };
  explicit Sha256(Implementation implementation = Implementation::fastest);
  void update(std::span<const std::uint8_t> bytes);
  void update(std::string_view text);
  std::string hex_digest();  // 64 lowercase hex digits; finalises the hasher

 private:
  void compress(const std::uint8_t* blocks, std::size_t count);
  void compress_portable(const std::uint8_t* block);
  std::uint32_t state_[8];
  bool hardware_ = false;
  std::uint8_t buffer_[64];
  std::size_t buffered_ = 0;
  std::uint64_t total_bytes_ = 0;
};

std::string sha256_hex(std::span<const std::uint8_t> bytes);
std::string sha256_hex(std::string_view text);
// Hash of a file's bytes; throws gpcomp::Error(file_not_found / io).
std::string sha256_file_hex(const std::string& path);

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::Sha256;
using runtime::sha256_hex;
using runtime::sha256_file_hex;
}  // namespace gpcomp
#endif
