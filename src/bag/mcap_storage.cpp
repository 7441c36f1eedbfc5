// MCAP storage (mcap.dev/spec): the records of the data section, in file order. Only what a
// reader of messages needs is interpreted: Header (checked first), Schema (the message type's
// name), Channel (topic, schema, encoding), Message, Chunk (decompressed, then its records read
// the same way) and DataEnd (the end of the data section). Every other record is skipped by its
// length, as the specification asks, and the summary section is not needed: the data section
// lists every schema and channel before its first message.
#include <cstddef>
#include <cstdint>
#include <algorithm>
#include <map>
#include <memory>
#include <new>
#include <string>
#include <string_view>
#include <vector>

#include <lz4frame.h>
#include <zstd.h>

#include "byte_cursor.hpp"
#include "bag_builder.hpp"
#include "gpcomp/bag/bag.hpp"
#include "gpcomp/runtime/error.hpp"

namespace gpcomp::bag {
namespace {

constexpr std::string_view kMagic("\x89MCAP0\r\n", 8);

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kDataEnd = 0x0F,
};

struct Channel {
  std::uint16_t schema = 0;
  std::size_t topic = 0;  // index in the builder's topics
};

// The output of a chunk's decompression: it grows with what the codec really produces, up to the
// size the chunk claims, so that a corrupt claim costs nothing until the data bear it out.
class GrowingOutput {
 public:
  GrowingOutput(std::uint64_t claimed, std::size_t input) : claimed_(claimed) {
    buffer_.resize(static_cast<std::size_t>(std::min<std::uint64_t>(claimed, std::max<std::uint64_t>(4 * std::uint64_t{input}, 1 << 16))));
  }
  char* free_space() { return buffer_.data() + used_; }
  std::size_t room() const { return buffer_.size() - used_; }
  void produced(std::size_t n) { used_ += n; }
  // More room, unless the buffer holds the claimed size already.
  bool grow() {
    if (buffer_.size() >= claimed_) return false;
    buffer_.resize(static_cast<std::size_t>(std::min<std::uint64_t>(claimed_, 2 * std::uint64_t{buffer_.size()})));
    return true;
  }
  // The bytes, which must be exactly the claimed size.
  std::string finish(const detail::ByteCursor& at, const char* codec) {
    if (used_ != claimed_) {
      at.fail(std::string("a ") + codec + " chunk gave " + std::to_string(used_) + " bytes, not the " + std::to_string(claimed_) + " it claims");
    }
    buffer_.resize(used_);
    return std::move(buffer_);
  }

 private:
  std::uint64_t claimed_;
  std::string buffer_;
  std::size_t used_ = 0;
};

std::string inflate_zstd(std::string_view in, GrowingOutput& out, const detail::ByteCursor& at) {
  const std::unique_ptr<ZSTD_DCtx, std::size_t (*)(ZSTD_DCtx*)> context(ZSTD_createDCtx(), ZSTD_freeDCtx);
  if (!context) at.fail("zstd: out of memory");
  ZSTD_inBuffer input{in.data(), in.size(), 0};
  while (true) {
    // Full at the claimed size: one more call with no room may still read a frame's end.
    const bool full = out.room() == 0 && !out.grow();
    ZSTD_outBuffer output{out.free_space(), out.room(), 0};
    const std::size_t before = input.pos;
    const std::size_t result = ZSTD_decompressStream(context.get(), &output, &input);
    if (ZSTD_isError(result)) at.fail(std::string("zstd chunk: ") + ZSTD_getErrorName(result));
    out.produced(output.pos);
    if (result == 0 && input.pos == input.size) break;  // every frame complete
    if (output.pos == 0 && input.pos == before) {
      at.fail(full ? "a zstd chunk holds more than the size it claims" : "a zstd chunk ends inside a frame (truncated or corrupt)");
    }
  }
  return out.finish(at, "zstd");
}

std::string inflate_lz4(std::string_view in, GrowingOutput& out, const detail::ByteCursor& at) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) at.fail("lz4: out of memory");
  const std::unique_ptr<LZ4F_dctx, LZ4F_errorCode_t (*)(LZ4F_dctx*)> context(raw, LZ4F_freeDecompressionContext);
  std::size_t consumed = 0;
  while (true) {
    const bool full = out.room() == 0 && !out.grow();  // as for zstd
    std::size_t room = out.room(), left = in.size() - consumed;
    const std::size_t result = LZ4F_decompress(context.get(), out.free_space(), &room, in.data() + consumed, &left, nullptr);
    if (LZ4F_isError(result)) at.fail(std::string("lz4 chunk: ") + LZ4F_getErrorName(result));
    out.produced(room);
    consumed += left;
    if (result == 0 && consumed == in.size()) break;  // every frame complete
    if (room == 0 && left == 0) {
      at.fail(full ? "an lz4 chunk holds more than the size it claims" : "an lz4 chunk ends inside a frame (truncated or corrupt)");
    }
  }
  return out.finish(at, "lz4");
}

class McapReader {
 public:
  McapReader(const std::string& source, detail::BagBuilder& out) : source_(source), out_(out) {}

  void read_file(std::string_view bytes) {
    if (bytes.size() < kMagic.size() || bytes.substr(0, kMagic.size()) != kMagic) {
      throw Error(ErrorCode::bad_log, source_ + ": not an MCAP file (its first bytes are not the MCAP magic)");
    }
    detail::ByteCursor cursor(bytes.substr(kMagic.size()), source_, kMagic.size());
    bool first = true;
    while (true) {
      if (cursor.at_end()) {
        cursor.fail("the file ends inside its data section, without the DataEnd record and footer (a truncated file: "
                    "was the recording stopped before it closed the bag?)");
      }
      const std::uint8_t opcode = cursor.u8("record opcode");
      if (first && opcode != kHeader) cursor.fail("the first record is not the MCAP Header");
      first = false;
      const std::size_t record_offset = cursor.file_offset();
      const std::uint64_t length = cursor.u64("record length");
      if (length > cursor.remaining()) {
        cursor.fail("a record (opcode " + std::to_string(opcode) + ") of " + std::to_string(length) + " bytes runs past the end of the file (" +
                    std::to_string(cursor.remaining()) + " bytes left): a truncated file");
      }
      detail::ByteCursor record(cursor.take(static_cast<std::size_t>(length), "record"), source_, record_offset + 8);
      if (opcode == kDataEnd || opcode == kFooter) return;
      read_record(opcode, record, /*in_chunk=*/false);
    }
  }

 private:
  void read_record(std::uint8_t opcode, detail::ByteCursor& record, bool in_chunk) {
    switch (opcode) {
      case kSchema: read_schema(record); break;
      case kChannel: read_channel(record); break;
      case kMessage: read_message(record); break;
      case kChunk:
        if (in_chunk) record.fail("a Chunk inside a Chunk");
        read_chunk(record);
        break;
      case kHeader:
        if (in_chunk) record.fail("a Header inside a Chunk");
        read_header(record);
        break;
      default: break;  // other records carry nothing a reader of messages needs
    }
  }

  void read_header(detail::ByteCursor& record) {
    record.prefixed_string("Header profile");
    record.prefixed_string("Header library");
  }

  void read_schema(detail::ByteCursor& record) {
    const std::uint16_t id = record.u16("Schema id");
    const std::string name(record.prefixed_string("Schema name"));
    record.prefixed_string("Schema encoding");
    record.prefixed_string("Schema data");
    if (id == 0) record.fail("Schema id 0 is reserved");
    schemas_[id] = name;
  }

  void read_channel(detail::ByteCursor& record) {
    const std::uint16_t id = record.u16("Channel id");
    const std::uint16_t schema = record.u16("Channel schema_id");
    const std::string topic(record.prefixed_string("Channel topic"));
    const std::string encoding(record.prefixed_string("Channel message_encoding"));
    // metadata: a map with a uint32 byte length; not needed.
    record.prefixed_string("Channel metadata");
    if (channels_.count(id) != 0) return;  // a repeat (summary copies, chunks): the first counts
    std::string type;
    if (schema != 0) {
      const auto found = schemas_.find(schema);
      if (found == schemas_.end()) record.fail("Channel " + std::to_string(id) + " (" + topic + ") names Schema " + std::to_string(schema) + ", which comes later or not at all");
      type = found->second;
    }
    channels_[id] = Channel{schema, out_.topic(topic, type, encoding)};
  }

  void read_message(detail::ByteCursor& record) {
    const std::uint16_t channel = record.u16("Message channel_id");
    record.u32("Message sequence");
    const std::uint64_t log_time = record.u64("Message log_time");
    record.u64("Message publish_time");
    const auto found = channels_.find(channel);
    if (found == channels_.end()) record.fail("a Message on Channel " + std::to_string(channel) + ", which is not defined before it");
    if (log_time > static_cast<std::uint64_t>(INT64_MAX)) record.fail("a Message log_time beyond the year 2262");
    out_.message(found->second.topic, static_cast<std::int64_t>(log_time), record.take(record.remaining(), "Message data"));
  }

  void read_chunk(detail::ByteCursor& record) {
    record.u64("Chunk message_start_time");
    record.u64("Chunk message_end_time");
    const std::uint64_t uncompressed_size = record.u64("Chunk uncompressed_size");
    record.u32("Chunk uncompressed_crc");
    const std::string compression(record.prefixed_string("Chunk compression"));
    const std::uint64_t stored = record.u64("Chunk records length");
    const std::size_t records_offset = record.file_offset();
    if (stored > record.remaining()) record.fail("Chunk records of " + std::to_string(stored) + " bytes run past the end of the Chunk");
    const std::string_view records = record.take(static_cast<std::size_t>(stored), "Chunk records");
    std::string inflated;
    std::string_view plain = records;
    if (!compression.empty()) {
      inflated = decompress(compression, records, uncompressed_size, record);
      plain = inflated;
    } else if (uncompressed_size != records.size()) {
      record.fail("an uncompressed Chunk of " + std::to_string(records.size()) + " bytes says it holds " + std::to_string(uncompressed_size));
    }
    detail::ByteCursor inner(plain, source_ + " (chunk at byte " + std::to_string(records_offset) + ", offsets within it)");
    while (!inner.at_end()) {
      const std::uint8_t opcode = inner.u8("record opcode");
      const std::size_t offset = inner.position();
      const std::uint64_t length = inner.u64("record length");
      if (length > inner.remaining()) inner.fail("a record of " + std::to_string(length) + " bytes runs past the end of its chunk");
      detail::ByteCursor nested(inner.take(static_cast<std::size_t>(length), "record"), inner.where(), offset + 8);
      read_record(opcode, nested, /*in_chunk=*/true);
    }
  }

  // The chunk's records: lz4 (the LZ4 frame format) or zstd, to exactly `size` bytes.
  std::string decompress(const std::string& compression, std::string_view in, std::uint64_t size, const detail::ByteCursor& at) const {
    GrowingOutput out(size, in.size());
    if (compression == "zstd") return inflate_zstd(in, out, at);
    if (compression == "lz4") return inflate_lz4(in, out, at);
    at.fail("Chunk compression '" + compression + "' (MCAP readers know '', lz4 and zstd)");
  }

  const std::string& source_;
  detail::BagBuilder& out_;
  std::map<std::uint16_t, std::string> schemas_;
  std::map<std::uint16_t, Channel> channels_;
};

}  // namespace

namespace detail {
void read_mcap(std::string_view bytes, const std::string& source, BagBuilder& out) {
  McapReader(source, out).read_file(bytes);
}
}  // namespace detail

BagMessages parse_mcap(std::string_view bytes, const std::string& source, const std::vector<std::string>& topics) {
  detail::BagBuilder builder(source, topics);
  try {
    detail::read_mcap(bytes, source, builder);
  } catch (const std::bad_alloc&) {
    throw Error(ErrorCode::bad_log, source + ": out of memory reading the bag's messages");
  }
  return builder.finish();
}

}  // namespace gpcomp::bag
