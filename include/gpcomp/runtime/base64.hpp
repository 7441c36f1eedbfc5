// Base64 (RFC 4648, standard alphabet, '=' padding), for the binary arrays of JSON model files.
// nlohmann-json writes CBOR byte strings natively but has no text form for them, and the runtime
// takes no other dependency, so this small codec lives here.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace gpcomp::runtime {

std::string base64_encode(std::span<const std::uint8_t> bytes);
// The bytes, or nothing if `text` is not canonical padded base64 (no white space, length a
// multiple of 4, '=' only at the end, unused bits zero).
std::optional<std::vector<std::uint8_t>> base64_decode(std::string_view text);

}  // namespace gpcomp::runtime

#ifndef GPCOMP_NO_DEPRECATED_NAMES
// The names before the move to gpcomp::runtime, kept so that consumers do not break.
namespace gpcomp {
using runtime::base64_encode;
using runtime::base64_decode;
}  // namespace gpcomp
#endif
