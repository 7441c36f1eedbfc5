// sqlite3 storage (rosbag2_storage_sqlite3, ROS 2 up to Humble's default): table `topics` (id,
// name, type, serialization_format) and table `messages` (topic_id, timestamp [ns], data), read
// through libsqlite3, read-only, in order of receive time as `ros2 bag play` replays them.
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>

#include <sqlite3.h>

#include "bag_builder.hpp"
#include "gpcomp/runtime/error.hpp"

namespace gpcomp::bag::detail {
namespace {

struct CloseDatabase {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct FinalizeStatement {
  void operator()(sqlite3_stmt* statement) const { sqlite3_finalize(statement); }
};
using Database = std::unique_ptr<sqlite3, CloseDatabase>;
using Statement = std::unique_ptr<sqlite3_stmt, FinalizeStatement>;

[[noreturn]] void fail(const std::string& path, sqlite3* db, const std::string& doing) {
  throw Error(ErrorCode::bad_log, path + ": " + doing + ": " + (db ? sqlite3_errmsg(db) : "out of memory") +
                                      " (not a rosbag2 sqlite3 file, or a truncated or corrupt one)");
}

Statement prepare(const std::string& path, sqlite3* db, const char* sql) {
  sqlite3_stmt* statement = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &statement, nullptr) != SQLITE_OK) fail(path, db, std::string("reading its tables"));
  return Statement(statement);
}

std::string text(sqlite3_stmt* statement, int column) {
  const unsigned char* value = sqlite3_column_text(statement, column);
  return value ? reinterpret_cast<const char*>(value) : "";
}

}  // namespace

void read_sqlite(const std::string& path, BagBuilder& out) {
  sqlite3* raw = nullptr;
  const int opened = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  Database db(raw);
  if (opened != SQLITE_OK) fail(path, raw, "opening it");

  std::unordered_map<std::int64_t, std::size_t> topic_of_id;
  Statement topics = prepare(path, db.get(), "SELECT id, name, type, serialization_format FROM topics ORDER BY id");
  int step;
  while ((step = sqlite3_step(topics.get())) == SQLITE_ROW) {
    topic_of_id[sqlite3_column_int64(topics.get(), 0)] =
        out.topic(text(topics.get(), 1), text(topics.get(), 2), text(topics.get(), 3));
  }
  if (step != SQLITE_DONE) fail(path, db.get(), "reading table topics");

  Statement messages = prepare(path, db.get(), "SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id");
  std::int64_t row = 0;
  while ((step = sqlite3_step(messages.get())) == SQLITE_ROW) {
    ++row;
    const auto topic = topic_of_id.find(sqlite3_column_int64(messages.get(), 0));
    if (topic == topic_of_id.end()) {
      throw Error(ErrorCode::bad_log, path + ": message row " + std::to_string(row) + " names topic id " +
                                          std::to_string(sqlite3_column_int64(messages.get(), 0)) + ", which table topics lacks");
    }
    const void* blob = sqlite3_column_blob(messages.get(), 2);
    const int size = sqlite3_column_bytes(messages.get(), 2);
    out.message(topic->second, sqlite3_column_int64(messages.get(), 1),
                std::string_view(static_cast<const char*>(blob), blob ? static_cast<std::size_t>(size) : 0));
  }
  if (step != SQLITE_DONE) fail(path, db.get(), "reading table messages");
}

}  // namespace gpcomp::bag::detail
