// ROS 2 bags (gpcomp/bag): the fixtures in tests/data/bags were written by independent writers
// (npm's @mcap/core, @foxglove/rosmsg2-serialization, better-sqlite3; make_fixtures.mjs there),
// with planar2.csv holding the values the messages carry.
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gpcomp/bag/bag.hpp"
#include "gpcomp/bag/joint_state.hpp"
#include "gpcomp/bag/joint_state_log.hpp"
#include "gpcomp/options/residual_settings.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/csv.hpp"
#include "test_support.hpp"

namespace {

using gpcomp::Error;
using gpcomp::ErrorCode;
using gpcomp::test_support::contains;
using gpcomp::test_support::error_message;
namespace bag = gpcomp::bag;

const std::string kBags = std::string(GPCOMP_TEST_DATA_DIR) + "/bags/";
const std::string kSeeds = std::string(GPCOMP_SOURCE_DIR) + "/fuzz/seeds/";
constexpr std::int64_t kFirstStamp = 1700000000900000000;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path;
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string write_temp(const std::string& name, const std::string& bytes) {
  const std::string path = (std::filesystem::temp_directory_path() / ("gpcomp_test_bag_" + name)).string();
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

bag::JointStateLogOptions chain_options(std::vector<std::string> topics = {"/joint_states"}) {
  bag::JointStateLogOptions o;
  o.topics = std::move(topics);
  o.joints = {"joint1", "joint2"};
  return o;
}

const std::vector<std::string> kColumns = {"t", "q_joint1", "q_joint2", "dq_joint1", "dq_joint2", "tau_joint1", "tau_joint2"};

// Bit for bit: the CSV holds the shortest decimal of each double the messages carry.
void expect_fixture_table(const bag::JointStateLog& log, Eigen::Index rows) {
  const gpcomp::table::CsvColumns csv = gpcomp::table::read_csv_columns(kBags + "planar2.csv", kColumns);
  ASSERT_EQ(log.table.column_names, kColumns);
  ASSERT_EQ(log.table.rows(), rows);
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < csv.cols(); ++j) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(log.table.values(i, j)), std::bit_cast<std::uint64_t>(csv.values(i, j)))
          << "row " << i << " column " << kColumns[static_cast<std::size_t>(j)];
    }
  }
}

TEST(Bag, EveryStorageGivesTheWritersValues) {
  for (const std::string file : {"planar2_zstd.mcap", "planar2_lz4.mcap", "planar2_plain.mcap", "planar2_db3", "planar2_db3/planar2_db3_0.db3"}) {
    SCOPED_TRACE(file);
    const bag::JointStateLog log = bag::read_joint_state_log(kBags + file, chain_options());
    expect_fixture_table(log, 400);
    EXPECT_EQ(log.joints, (std::vector<std::string>{"joint1", "joint2"}));
    EXPECT_EQ(log.other_joints, std::vector<std::string>{"gripper"});
    EXPECT_TRUE(log.velocity);
    EXPECT_EQ(log.start_ns, kFirstStamp);
    EXPECT_EQ(log.table.line_numbers.front(), 1u);
    EXPECT_EQ(log.table.line_numbers.back(), 400u);
    EXPECT_EQ(log.table.path, kBags + file + ":/joint_states");
  }
}

TEST(Bag, ListsEveryTopicAndKeepsOnlyTheSelected) {
  const bag::BagMessages all = bag::read_bag(kBags + "planar2_zstd.mcap", {"/chatter"});
  ASSERT_EQ(all.topics.size(), 4u);
  std::size_t selected = 0;
  for (const bag::Topic& t : all.topics) {
    if (t.name == "/joint_states") {
      EXPECT_EQ(t.messages, 400u);
    }
    if (t.name == "/joint_states_nan" || t.name == "/joint_states_backwards") {
      EXPECT_EQ(t.messages, 50u);
    }
    if (t.name == "/chatter") {
      EXPECT_EQ(t.type, "std_msgs/msg/String");
      EXPECT_EQ(t.messages, 5u);
    } else {
      EXPECT_EQ(t.type, bag::kJointStateType);
    }
    EXPECT_EQ(t.serialization, "cdr");
  }
  for (const bag::Message& m : all.messages) selected += all.topics[m.topic].name == "/chatter";
  EXPECT_EQ(selected, 5u);
  EXPECT_EQ(all.messages.size(), 5u);
}

TEST(Bag, WithoutJointsTakesEveryJointInMessageOrder) {
  const bag::JointStateLog log = bag::read_joint_state_log(kBags + "planar2_plain.mcap", bag::JointStateLogOptions{});
  EXPECT_EQ(log.joints, (std::vector<std::string>{"gripper", "joint2", "joint1"}));
  EXPECT_TRUE(log.other_joints.empty());
  EXPECT_EQ(log.table.column_names.size(), 10u);
  EXPECT_EQ(log.table.column_names[1], "q_gripper");
  EXPECT_EQ(log.table.values(5, 1), 0.01);
}

TEST(Bag, ReceiveTimeIsTheRecordersClock) {
  bag::JointStateLogOptions o = chain_options();
  o.time = bag::TimeSource::receive;
  for (const std::string file : {"planar2_zstd.mcap", "planar2_db3"}) {
    const bag::JointStateLog log = bag::read_joint_state_log(kBags + file, o);
    ASSERT_EQ(log.table.rows(), 400);
    // The writer's receive time: stamp + 300 us + (i mod 7) x 10 us.
    EXPECT_EQ(log.start_ns, kFirstStamp + 300000);
    for (Eigen::Index i = 0; i < 400; ++i) {
      const std::int64_t expected = i * 1000000 + (i % 7) * 10000;
      ASSERT_EQ(log.table.values(i, 0), static_cast<double>(expected) / 1e9) << file << " row " << i;
    }
  }
}

TEST(Bag, TopicsPublishedApartMergeToTheSameTable) {
  // Positions and velocities on one topic, efforts on another, with equal header stamps.
  expect_fixture_table(bag::read_joint_state_log(kBags + "planar2_split.mcap", chain_options({"/arm/positions", "/arm/efforts"})), 200);
  // The order of the topics only matters for a quantity both carry.
  expect_fixture_table(bag::read_joint_state_log(kBags + "planar2_split.mcap", chain_options({"/arm/efforts", "/arm/positions"})), 200);
  // One topic alone lacks the efforts, and says where they might be.
  EXPECT_TRUE(contains(error_message([] { bag::read_joint_state_log(kBags + "planar2_split.mcap", chain_options({"/arm/positions"})); },
                                     ErrorCode::missing_column),
                       "joint joint1 has no efforts on /arm/positions"));
}

TEST(Bag, EffortsAtOtherTimesAreInterpolated) {
  // By receive time, each effort arrives 20 us after its position: the efforts are taken between
  // their neighbours, and the first row, before any effort, is left out.
  bag::JointStateLogOptions o = chain_options({"/arm/positions", "/arm/efforts"});
  o.time = bag::TimeSource::receive;
  const bag::JointStateLog log = bag::read_joint_state_log(kBags + "planar2_split.mcap", o);
  const gpcomp::table::CsvColumns csv = gpcomp::table::read_csv_columns(kBags + "planar2.csv", kColumns);
  ASSERT_EQ(log.table.rows(), 199);
  EXPECT_EQ(log.table.line_numbers.front(), 2u);
  for (Eigen::Index r = 0; r < 199; ++r) {
    const Eigen::Index i = r + 1;  // the message of this row
    // positions exact; the effort 20 us before message i's arrives: between efforts i-1 and i,
    // at the fraction (step - 20 us) / step of the way, step the receive-time step.
    EXPECT_EQ(log.table.values(r, 1), csv.values(i, 1));
    const double step = 1000000.0 + ((i % 7) - ((i - 1) % 7)) * 10000.0;
    const double w = (step - 20000.0) / step;
    for (Eigen::Index j : {5, 6}) {
      const double expected = csv.values(i - 1, j) + w * (csv.values(i, j) - csv.values(i - 1, j));
      ASSERT_NEAR(log.table.values(r, j), expected, 1e-12) << "row " << r;
    }
  }
}

TEST(Bag, BadContentIsAClearError) {
  const std::string zstd = kBags + "planar2_zstd.mcap";
  EXPECT_TRUE(contains(error_message([&] { bag::read_joint_state_log(zstd, chain_options({"/nope"})); }, ErrorCode::missing_column),
                       "no topic /nope (the bag has /chatter (std_msgs/msg/String, 5 messages), /joint_states "
                       "(sensor_msgs/msg/JointState, 400 messages)"));
  EXPECT_TRUE(contains(error_message([&] { bag::read_joint_state_log(zstd, chain_options({"/chatter"})); }, ErrorCode::bad_log),
                       "topic /chatter carries std_msgs/msg/String, not sensor_msgs/msg/JointState"));
  EXPECT_TRUE(contains(error_message([&] { bag::read_joint_state_log(zstd, chain_options({"/joint_states_nan"})); }, ErrorCode::non_finite),
                       zstd + ":/joint_states_nan:21: joint joint1's effort is NaN"));
  EXPECT_TRUE(contains(error_message([&] { bag::read_joint_state_log(zstd, chain_options({"/joint_states_backwards"})); }, ErrorCode::bad_time),
                       zstd + ":/joint_states_backwards:31: the header stamp goes back 5000000 ns from message 30"));
  bag::JointStateLogOptions other = chain_options();
  other.joints = {"joint1", "elbow"};
  EXPECT_TRUE(contains(error_message([&] { bag::read_joint_state_log(zstd, other); }, ErrorCode::missing_column),
                       "joint elbow has no positions in the JointState messages (joints there: gripper, joint2, joint1)"));
}

TEST(Bag, BadFilesAreAClearError) {
  EXPECT_TRUE(contains(error_message([] { bag::read_bag(kBags + "absent.mcap", {}); }, ErrorCode::file_not_found), "absent.mcap"));
  EXPECT_TRUE(contains(error_message([] { bag::read_bag(kBags, {}); }, ErrorCode::file_not_found), "without metadata.yaml"));
  EXPECT_TRUE(contains(error_message([] { bag::read_bag(kBags + "planar2.csv", {}); }, ErrorCode::bad_log), "neither an MCAP nor a sqlite3 file"));

  const std::string db3 = read_bytes(kBags + "planar2_db3/planar2_db3_0.db3");
  const std::string cut_db3 = write_temp("cut.db3", db3.substr(0, db3.size() / 2));
  EXPECT_TRUE(contains(error_message([&] { bag::read_bag(cut_db3, {"/joint_states"}); }, ErrorCode::bad_log), "malformed"));

  // An unknown chunk compression: the first "zstd" of the file is the first chunk's.
  std::string mcap = read_bytes(kBags + "planar2_zstd.mcap");
  mcap.replace(mcap.find("zstd"), 4, "zstx");
  EXPECT_TRUE(contains(error_message([&] { bag::parse_mcap(mcap, "renamed.mcap", {}); }, ErrorCode::bad_log), "Chunk compression 'zstx'"));

  const std::filesystem::path folder = std::filesystem::temp_directory_path() / "gpcomp_test_bag_folder";
  std::filesystem::create_directories(folder);
  std::ofstream(folder / "metadata.yaml") << "rosbag2_bagfile_information:\n  version: 5\n  relative_file_paths: [a.db3\n";
  EXPECT_TRUE(contains(error_message([&] { bag::read_bag(folder.string(), {}); }, ErrorCode::bad_log), "metadata.yaml:"));
  std::ofstream(folder / "metadata.yaml") << "rosbag2_bagfile_information:\n  version: 5\n";
  EXPECT_TRUE(contains(error_message([&] { bag::read_bag(folder.string(), {}); }, ErrorCode::bad_log), "metadata.yaml:2:3: expected relative_file_paths"));
  std::ofstream(folder / "metadata.yaml") << "rosbag2_bagfile_information:\n  version: 5\n  compression_mode: FILE\n"
                                              "  relative_file_paths: [a.db3.zstd]\n";
  EXPECT_TRUE(contains(error_message([&] { bag::read_bag(folder.string(), {}); }, ErrorCode::bad_log),
                       "metadata.yaml:3:21: compression_mode FILE is not read"));
  // Before version 4 the paths begin with the bag folder's own name.
  std::filesystem::copy_file(kBags + "planar2_db3/planar2_db3_0.db3", folder / "old_0.db3", std::filesystem::copy_options::overwrite_existing);
  std::ofstream(folder / "metadata.yaml") << "rosbag2_bagfile_information:\n  version: 3\n  relative_file_paths: [" +
                                                 folder.filename().string() + "/old_0.db3]\n";
  EXPECT_EQ(bag::read_bag(folder.string(), {"/joint_states"}).messages.size(), 400u);
}

// The offset of the first Chunk record's content in an MCAP file.
std::size_t first_chunk(const std::string& bytes) {
  std::size_t at = 8;  // after the magic
  while (at + 9 <= bytes.size()) {
    std::uint64_t length = 0;
    std::memcpy(&length, bytes.data() + at + 1, 8);  // little-endian, as this machine
    if (bytes[at] == 0x06) return at + 9;
    at += 9 + static_cast<std::size_t>(length);
  }
  ADD_FAILURE() << "no chunk";
  return 0;
}

TEST(Bag, ChunkSizesThatDoNotMatchTheirDataAreRefused) {
  for (const std::string file : {"planar2_zstd.mcap", "planar2_lz4.mcap"}) {
    const std::string codec = file == "planar2_zstd.mcap" ? "zstd" : "lz4";
    std::string bytes = read_bytes(kBags + file);
    const std::size_t chunk = first_chunk(bytes);
    std::uint64_t claimed = 0;
    std::memcpy(&claimed, bytes.data() + chunk + 16, 8);
    // A claim of 60 GB: refused by what the data give, with nothing of that size allocated.
    const std::uint64_t huge = 60'000'000'000;
    std::memcpy(bytes.data() + chunk + 16, &huge, 8);
    EXPECT_TRUE(contains(error_message([&] { bag::parse_mcap(bytes, file, {}); }, ErrorCode::bad_log),
                         "a " + codec + " chunk gave " + std::to_string(claimed) + " bytes, not the 60000000000 it claims"));
    // A claim smaller than the data.
    const std::uint64_t small = claimed - 1;
    std::memcpy(bytes.data() + chunk + 16, &small, 8);
    EXPECT_TRUE(contains(error_message([&] { bag::parse_mcap(bytes, file, {}); }, ErrorCode::bad_log), "chunk holds more than the size it claims"));
  }
}

TEST(Bag, GapsAreNotInterpolatedAcross) {
  // Efforts 20 us after the positions (receive time); five efforts lost in a row.
  bag::BagMessages messages = bag::read_bag(kBags + "planar2_split.mcap", {"/arm/positions", "/arm/efforts"});
  std::erase_if(messages.messages, [&](const bag::Message& m) {
    return messages.topics[m.topic].name == "/arm/efforts" && m.number >= 100 && m.number < 105;
  });
  bag::JointStateLogOptions o = chain_options({"/arm/positions", "/arm/efforts"});
  o.time = bag::TimeSource::receive;
  EXPECT_TRUE(contains(error_message([&] { bag::joint_state_log(messages, o); }, ErrorCode::bad_time),
                       ":/arm/efforts:105: joint joint1's effort has a gap of 6."));
  o.topics = {"/arm/positions", "/arm/positions"};
  EXPECT_TRUE(contains(error_message([&] { bag::joint_state_log(messages, o); }, ErrorCode::usage), "topic /arm/positions twice"));
}

TEST(Bag, EveryTruncationOfAnMcapFileIsRefused) {
  // Prefixes cut inside every kind of record (header, schema, chunks, summary), chunked and not.
  for (const std::string file : {"planar2_zstd.mcap", "planar2_plain.mcap"}) {
    const std::string bytes = read_bytes(kBags + file);
    std::size_t refused = 0, cuts = 0;
    for (std::size_t n = 0; n < bytes.size(); n += 1 + n / 16) {
      ++cuts;
      try {
        bag::parse_mcap(std::string_view(bytes).substr(0, n), file, {"/joint_states"});
      } catch (const Error& e) {
        refused += e.code() == ErrorCode::bad_log;
        continue;
      }
      // Only a cut after the DataEnd record leaves every message readable.
      const bag::BagMessages whole = bag::parse_mcap(bytes, file, {"/joint_states"});
      EXPECT_EQ(bag::parse_mcap(std::string_view(bytes).substr(0, n), file, {"/joint_states"}).messages.size(), whole.messages.size()) << n;
      ++refused;
    }
    EXPECT_EQ(refused, cuts);
  }
}

// A JointState in CDR, written here for the big-endian case the npm writer does not make; the
// little-endian output is checked against that writer's bytes first.
class CdrWriter {
 public:
  explicit CdrWriter(bool big_endian) : big_(big_endian) { bytes_ = {0, static_cast<char>(big_endian ? 0 : 1), 0, 0}; }
  void u32(std::uint32_t v) { put(v, 4); }
  void f64(double v) { put(std::bit_cast<std::uint64_t>(v), 8); }
  void str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size() + 1));
    bytes_ += s;
    bytes_ += '\0';
  }
  void doubles(const std::vector<double>& v) {
    u32(static_cast<std::uint32_t>(v.size()));
    for (double x : v) f64(x);
  }
  const std::string& bytes() const { return bytes_; }

 private:
  void put(std::uint64_t v, std::size_t n) {
    while ((bytes_.size() - 4) % n != 0) bytes_ += '\0';
    for (std::size_t i = 0; i < n; ++i) bytes_ += static_cast<char>(v >> (8 * (big_ ? n - 1 - i : i)));
  }
  bool big_;
  std::string bytes_;
};

bag::JointState message0() {
  // Row 0 of planar2.csv, in the messages' order of joints.
  const gpcomp::table::CsvColumns csv = gpcomp::table::read_csv_columns(kBags + "planar2.csv", kColumns);
  bag::JointState m;
  m.stamp_ns = kFirstStamp;
  m.name = {"gripper", "joint2", "joint1"};
  m.position = {0.01, csv.values(0, 2), csv.values(0, 1)};
  m.velocity = {0.0, csv.values(0, 4), csv.values(0, 3)};
  m.effort = {0.0, csv.values(0, 6), csv.values(0, 5)};
  return m;
}

std::string encode(const bag::JointState& m, bool big_endian) {
  CdrWriter w(big_endian);
  w.u32(static_cast<std::uint32_t>(m.stamp_ns / 1000000000));
  w.u32(static_cast<std::uint32_t>(m.stamp_ns % 1000000000));
  w.str(m.frame_id);
  w.u32(static_cast<std::uint32_t>(m.name.size()));
  for (const std::string& n : m.name) w.str(n);
  w.doubles(m.position);
  w.doubles(m.velocity);
  w.doubles(m.effort);
  return w.bytes();
}

void expect_same(const bag::JointState& a, const bag::JointState& b) {
  EXPECT_EQ(a.stamp_ns, b.stamp_ns);
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.effort, b.effort);
}

TEST(JointStateCdr, DecodesBothByteOrders) {
  const std::string npm = read_bytes(kSeeds + "fuzz_joint_state_cdr/message0.cdr");
  const bag::JointState expected = message0();
  ASSERT_EQ(encode(expected, false), npm);  // this writer agrees with the independent one
  bag::JointState decoded;
  bag::decode_joint_state(npm, "npm", decoded);
  expect_same(decoded, expected);
  EXPECT_TRUE(std::signbit(decoded.velocity[1]));  // -0 kept
  bag::decode_joint_state(encode(expected, true), "big-endian", decoded);
  expect_same(decoded, expected);
  // Empty arrays (a topic with efforts only) decode as empty.
  bag::decode_joint_state(read_bytes(kSeeds + "fuzz_joint_state_cdr/efforts_only.cdr"), "efforts", decoded);
  EXPECT_TRUE(decoded.position.empty());
  EXPECT_TRUE(decoded.velocity.empty());
  EXPECT_EQ(decoded.effort, expected.effort);
}

TEST(Bag, AJointTwiceInOneMessageIsRefused) {
  bag::JointState twice = message0();
  twice.name = {"joint1", "joint2", "joint1"};
  bag::BagMessages messages;
  messages.source = "made.mcap";
  messages.topics = {bag::Topic{"/joint_states", bag::kJointStateType, "cdr", 1}};
  messages.data = encode(twice, false);
  messages.messages = {bag::Message{0, 1, 0, 0, messages.data.size()}};
  EXPECT_TRUE(contains(error_message([&] { bag::joint_state_log(messages, bag::JointStateLogOptions{}); }, ErrorCode::bad_log),
                       "made.mcap:/joint_states:1: joint joint1 appears twice in one message"));
}

TEST(JointStateCdr, RefusesEveryTruncationAndBadCounts) {
  const std::string bytes = read_bytes(kSeeds + "fuzz_joint_state_cdr/message0.cdr");
  bag::JointState out;
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_TRUE(contains(error_message([&] { bag::decode_joint_state(bytes.substr(0, n), "cut", out); }, ErrorCode::bad_log), "cut: byte "))
        << n;
  }
  std::string xcdr2 = bytes;
  xcdr2[1] = 7;
  EXPECT_TRUE(contains(error_message([&] { bag::decode_joint_state(xcdr2, "x", out); }, ErrorCode::bad_log), "not XCDR2"));
  bag::JointState short_effort = message0();
  short_effort.effort.pop_back();
  EXPECT_TRUE(contains(error_message([&] { bag::decode_joint_state(encode(short_effort, false), "m", out); }, ErrorCode::bad_log),
                       "effort has 2 values for 3 names"));
  std::string huge = bytes;
  huge[20] = huge[21] = huge[22] = static_cast<char>(0xff);  // name count 0xffffff03
  EXPECT_TRUE(contains(error_message([&] { bag::decode_joint_state(huge, "m", out); }, ErrorCode::bad_log), "do not fit in the message"));
}

TEST(BagSettings, ChecksTopicsAndTimeSource) {
  gpcomp::options::BagSettings s;
  EXPECT_EQ(gpcomp::options::to_joint_state_log_options(s, {}).time, bag::TimeSource::header);
  s.time_source = "receive";
  EXPECT_EQ(gpcomp::options::to_joint_state_log_options(s, {}).time, bag::TimeSource::receive);
  s.time_source = "arrival";
  EXPECT_TRUE(contains(error_message([&] { gpcomp::options::to_joint_state_log_options(s, {}); }, ErrorCode::usage), "time source 'arrival'"));
  s.time_source = "header";
  s.topic = {"/a", "/a"};
  EXPECT_TRUE(contains(error_message([&] { gpcomp::options::to_joint_state_log_options(s, {}); }, ErrorCode::usage), "/a twice"));
  s.topic = {};
  error_message([&] { gpcomp::options::to_joint_state_log_options(s, {}); }, ErrorCode::usage);
}

TEST(BagSettings, BagColumnsComeFromJointNames) {
  const bag::JointStateLog log = bag::read_joint_state_log(kBags + "planar2_zstd.mcap", chain_options());
  gpcomp::options::ResidualSettings s;
  gpcomp::options::use_bag_columns(s, log);
  EXPECT_EQ(s.q, (std::vector<std::string>{"q_joint1", "q_joint2"}));
  EXPECT_EQ(s.dq, (std::vector<std::string>{"dq_joint1", "dq_joint2"}));
  EXPECT_EQ(s.tau, (std::vector<std::string>{"tau_joint1", "tau_joint2"}));
  EXPECT_EQ(s.time, "t");
  const gpcomp::table::CsvColumns columns = bag::select_columns(log, {"t", "tau_joint2"});
  EXPECT_EQ(columns.values.col(1), log.table.values.col(6));
  EXPECT_TRUE(contains(error_message([&] { bag::select_columns(log, {"q_elbow"}); }, ErrorCode::missing_column), "no column q_elbow"));
  gpcomp::options::ResidualSettings named;
  named.q = {"q1"};
  error_message([&] { gpcomp::options::use_bag_columns(named, log); }, ErrorCode::usage);
}

}  // namespace
