// MCAP storage (mcap.dev/spec): the records of the data section, in file order. Only what a
// reader of messages needs is interpreted: Header (checked first), Schema (the message type's
// name), Channel (topic, schema, encoding), Message, Chunk (decompressed, then its records read
// the same way) and DataEnd (the end of the data section). Every other record is skipped by its
// length, as the specification asks, and the summary section is not needed: the data section
// lists every schema and channel before its first message.
#include <cstddef>
#include <cstdint>
#include <map>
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
    // A chunk can only expand so far; a larger claim is corruption, not a reason to allocate.
    constexpr std::uint64_t kMaxRatio = 1u << 16;
    if (size > (in.size() + 64) * kMaxRatio) at.fail("a Chunk claims " + std::to_string(size) + " bytes uncompressed from " + std::to_string(in.size()));
    std::string out(static_cast<std::size_t>(size), '\0');
    if (compression == "zstd") {
      const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
      if (ZSTD_isError(n)) at.fail(std::string("zstd chunk: ") + ZSTD_getErrorName(n));
      if (n != out.size()) at.fail("a zstd chunk gave " + std::to_string(n) + " bytes, not the " + std::to_string(size) + " it claims");
      return out;
    }
    if (compression == "lz4") {
      LZ4F_dctx* context = nullptr;
      if (LZ4F_isError(LZ4F_createDecompressionContext(&context, LZ4F_VERSION))) at.fail("lz4: out of memory");
      std::size_t written = 0, consumed = 0;
      std::size_t result = 1;
      while (result != 0 && consumed < in.size() && written < out.size()) {
        std::size_t out_room = out.size() - written, in_left = in.size() - consumed;
        result = LZ4F_decompress(context, out.data() + written, &out_room, in.data() + consumed, &in_left, nullptr);
        if (LZ4F_isError(result)) {
          const std::string reason = LZ4F_getErrorName(result);
          LZ4F_freeDecompressionContext(context);
          at.fail("lz4 chunk: " + reason);
        }
        written += out_room;
        consumed += in_left;
        if (out_room == 0 && in_left == 0) break;
      }
      LZ4F_freeDecompressionContext(context);
      if (written != out.size()) at.fail("an lz4 chunk gave " + std::to_string(written) + " bytes, not the " + std::to_string(size) + " it claims");
      return out;
    }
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
  detail::read_mcap(bytes, source, builder);
  return builder.finish();
}

}  // namespace gpcomp::bag
