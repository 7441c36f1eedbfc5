// make_fixtures.mjs: writes the ROS 2 bag fixtures in this folder.
//
// What it writes (README.md has the details):
//   planar2_zstd.mcap   chunked MCAP, zstd chunks, 4 channels
//   planar2_lz4.mcap    the same content, lz4 (frame format) chunks
//   planar2_plain.mcap  /joint_states only, no chunks, no compression
//   planar2_split.mcap  chunked, uncompressed; positions and efforts on two topics
//   planar2_db3/        rosbag2 sqlite3 (Humble) bag folder: metadata.yaml + planar2_db3_0.db3
//   planar2.csv         the /joint_states values as the C++ reader should see them
//   ../../../fuzz/seeds/fuzz_mcap/*.mcap, ../../../fuzz/seeds/fuzz_joint_state_cdr/*.cdr
//                       small seeds of the bag fuzz targets (3 messages; one CDR message)
//
// Rerun:  cd tests/data/bags && npm ci && node make_fixtures.mjs
// Benchmark bag (not committed): node make_fixtures.mjs --large N OUT.mcap writes N JointState
// messages of 7 joints at 1 kHz, zstd chunks of 1 MiB, as `ros2 bag record` would (tools/bench/bag_read.sh).
// (then `node check_fixtures.mjs` reads everything back with other decoders).
//
// Why this exists: the C++ bag reader must be tested on bags it did not write
// itself, so every byte here comes from third-party writers (npm packages,
// versions pinned in package.json). The output is deterministic: fixed stamps,
// no clock, no randomness; running it twice gives byte-identical files.

import { rmSync, mkdirSync, writeFileSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

import { McapWriter, TempBuffer, LIBRARY_IDENTIFIER } from "@mcap/core";
import { parse as parseMsgDef } from "@foxglove/rosmsg";
import { MessageWriter } from "@foxglove/rosmsg2-serialization";
import zstd from "@foxglove/wasm-zstd";
import lz4js from "lz4js";
import Database from "better-sqlite3";

const HERE = dirname(fileURLToPath(import.meta.url));

// ---------------------------------------------------------------------------
// Message definitions: the ROS 2 Humble .msg files verbatim (comments included),
// because rosbag2 stores the file text, not a normalised form.

const TIME_MSG = `# This message communicates ROS Time defined here:
# https://design.ros2.org/articles/clock_and_time.html

# The seconds component, valid over all int32 values.
int32 sec

# The nanoseconds component, valid in the range [0, 10e9).
uint32 nanosec
`;

const HEADER_MSG = `# Standard metadata for higher-level stamped data types.
# This is generally used to communicate timestamped data
# in a particular coordinate frame.

# Two-integer timestamp that is expressed as seconds and nanoseconds.
builtin_interfaces/Time stamp

# Transform frame with which this data is associated.
string frame_id
`;

const JOINT_STATE_MSG = `# This is a message that holds data to describe the state of a set of torque controlled joints.
#
# The state of each joint (revolute or prismatic) is defined by:
#  * the position of the joint (rad or m),
#  * the velocity of the joint (rad/s or m/s) and
#  * the effort that is applied in the joint (Nm or N).
#
# Each joint is uniquely identified by its name
# The header specifies the time at which the joint states were recorded. All the joint states
# in one message have to be recorded at the same time.
#
# This message consists of a multiple arrays, one for each part of the joint state.
# The goal is to make each of the fields optional. When e.g. your joints have no
# effort associated with them, you can leave the effort array empty.
#
# All arrays in this message should have the same size, or be empty.
# This is the only way to uniquely associate the joint name with the correct
# states.

std_msgs/Header header

string[] name
float64[] position
float64[] velocity
float64[] effort
`;

const STRING_MSG = `# This was originally provided as an example message.
# It is deprecated as of Foxy
# It is recommended to create your own semantically meaningful message.
# However if you would like to continue using this please use the equivalent in example_msgs.

string data
`;

// rosbag2's "ros2msg" encoding (rosbag2_storage_mcap message_definition_cache):
// root text, then for each dependency depth-first: "\n" + 80 '=' + "\nMSG: <type>\n" + text.
function ros2msg(rootText, deps) {
  const sep = "=".repeat(80);
  return rootText + deps.map(([type, text]) => `\n${sep}\nMSG: ${type}\n${text}`).join("");
}

const SCHEMAS = {
  "sensor_msgs/msg/JointState": ros2msg(JOINT_STATE_MSG, [
    ["std_msgs/Header", HEADER_MSG],
    ["builtin_interfaces/Time", TIME_MSG],
  ]),
  "std_msgs/msg/String": STRING_MSG,
};

// Serialisers built from that same schema text, so the CDR bytes and the stored
// schema cannot disagree. MessageWriter writes little-endian CDR (00 01 00 00).
const WRITERS = Object.fromEntries(
  Object.entries(SCHEMAS).map(([name, text]) => [name, new MessageWriter(parseMsgDef(text, { ros2: true }))]),
);
const cdr = (type, msg) => WRITERS[type].writeMessage(msg);

// The QoS string rosbag2 (Humble) records for a default reliable/volatile publisher.
const QOS =
  "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n" +
  "  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n" +
  "    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false";

// ---------------------------------------------------------------------------
// The data. All times are BigInt nanoseconds so nothing is rounded.

const N = 400; // 1 kHz for 0.4 s
const FIRST_STAMP_NS = 1_700_000_000_900_000_000n; // rolls into sec 1700000001 at i = 100
const stampNs = (i) => FIRST_STAMP_NS + BigInt(i) * 1_000_000n;
// Receive time = stamp + 300 us transport delay + jitter, so header and log time differ.
const recvNs = (i) => stampNs(i) + 300_000n + BigInt(i % 7) * 10_000n;
const toTime = (ns) => ({ sec: Number(ns / 1_000_000_000n), nanosec: Number(ns % 1_000_000_000n) });

// Message order of joints: a joint the URDF lacks, then the URDF's joints reversed,
// so the reader has to map by name.
const NAMES = ["gripper", "joint2", "joint1"];

function sample(i) {
  // t is computed exactly as the C++ side will (double(diff) / 1e9), and the
  // same t feeds the formulas, so the CSV and the messages hold the same doubles.
  const t = Number(stampNs(i) - FIRST_STAMP_NS) / 1e9;
  const w1 = 2 * Math.PI * 0.5;
  const w2 = 2 * Math.PI * 0.8;
  const q1 = 0.6 * Math.sin(w1 * t) + 0.3;
  const dq1 = 0.6 * w1 * Math.cos(w1 * t);
  const q2 = 0.4 * Math.cos(w2 * t);
  const dq2 = -0.4 * w2 * Math.sin(w2 * t);
  const tau1 = 9.0 * Math.cos(q1) + 0.5 * Math.sin(3 * t);
  const tau2 = 2.5 * Math.cos(q1 + q2) - 0.2;
  return { t, q1, q2, dq1, dq2, tau1, tau2 };
}
const SAMPLES = Array.from({ length: N }, (_, i) => sample(i));

// A JointState in NAMES order; `parts` picks which arrays are filled (others stay empty).
function jointState(i, { stamp = stampNs(i), parts = "pve", tau1 = SAMPLES[i].tau1 } = {}) {
  const s = SAMPLES[i];
  return cdr("sensor_msgs/msg/JointState", {
    header: { stamp: toTime(stamp), frame_id: "" },
    name: NAMES,
    position: parts.includes("p") ? [0.01, s.q2, s.q1] : [],
    velocity: parts.includes("v") ? [0.0, s.dq2, s.dq1] : [],
    effort: parts.includes("e") ? [0.0, s.tau2, tau1] : [],
  });
}

const range = (n) => Array.from({ length: n }, (_, i) => i);

// Each topic: name, type, and its messages as { logTime, data }.
const TOPIC_JOINT_STATES = {
  topic: "/joint_states",
  type: "sensor_msgs/msg/JointState",
  messages: range(N).map((i) => ({ logTime: recvNs(i), data: jointState(i) })),
};
// Five strings spread over the recording, at receive offsets no joint message uses.
const TOPIC_CHATTER = {
  topic: "/chatter",
  type: "std_msgs/msg/String",
  messages: range(5).map((k) => ({
    logTime: FIRST_STAMP_NS + BigInt(k) * 80_000_000n + 150_000n,
    data: cdr("std_msgs/msg/String", { data: `hello ${k}` }),
  })),
};
// A NaN effort (joint1, message 20) the reader must notice.
const TOPIC_NAN = {
  topic: "/joint_states_nan",
  type: "sensor_msgs/msg/JointState",
  messages: range(50).map((i) => ({ logTime: recvNs(i), data: jointState(i, i === 20 ? { tau1: NaN } : {}) })),
};
// Header stamp of message 30 goes 5 ms behind message 29's; receive times still increase.
const TOPIC_BACKWARDS = {
  topic: "/joint_states_backwards",
  type: "sensor_msgs/msg/JointState",
  messages: range(50).map((i) => ({
    logTime: recvNs(i),
    data: jointState(i, i === 30 ? { stamp: stampNs(29) - 5_000_000n } : {}),
  })),
};
// Split: positions+velocities and efforts on two topics with equal header stamps;
// the effort message arrives 20 us after its position message.
const SPLIT_N = 200; // not 400: uncompressed, 400 pairs would make the file ~135 KB
const TOPIC_ARM_POSITIONS = {
  topic: "/arm/positions",
  type: "sensor_msgs/msg/JointState",
  messages: range(SPLIT_N).map((i) => ({ logTime: recvNs(i), data: jointState(i, { parts: "pv" }) })),
};
const TOPIC_ARM_EFFORTS = {
  topic: "/arm/efforts",
  type: "sensor_msgs/msg/JointState",
  messages: range(SPLIT_N).map((i) => ({ logTime: recvNs(i) + 20_000n, data: jointState(i, { parts: "e" }) })),
};

// Messages of several topics in receive-time order, as a recorder would see them;
// the sort is stable, so equal times keep topic order and the output is fixed.
function interleave(topics) {
  const all = topics.flatMap((t, c) => t.messages.map((m, seq) => ({ ...m, c, seq })));
  return all.sort((a, b) => (a.logTime < b.logTime ? -1 : a.logTime > b.logTime ? 1 : 0));
}

// ---------------------------------------------------------------------------
// MCAP, with rosbag2's conventions (profile ros2, ros2msg schemas, cdr messages,
// offered_qos_profiles in channel metadata).

const COMPRESSORS = {
  none: undefined,
  zstd: (data) => ({ compression: "zstd", compressedData: zstd.compress(data, 3) }),
  // MCAP's "lz4" is the LZ4 frame format, which is what lz4js.compress writes.
  lz4: (data) => ({ compression: "lz4", compressedData: new Uint8Array(lz4js.compress(data)) }),
};

async function writeMcap(file, topics, { useChunks = true, compression = "none", chunkSize = 16 * 1024 } = {}) {
  const buffer = new TempBuffer();
  const writer = new McapWriter({
    writable: buffer,
    useChunks,
    chunkSize, // 16 KiB by default: small, so the fixtures hold several chunks
    compressChunk: COMPRESSORS[compression],
  });
  await writer.start({ profile: "ros2", library: LIBRARY_IDENTIFIER });
  const schemaIds = new Map();
  const channelIds = [];
  for (const t of topics) {
    if (!schemaIds.has(t.type)) {
      const data = new TextEncoder().encode(SCHEMAS[t.type]);
      schemaIds.set(t.type, await writer.registerSchema({ name: t.type, encoding: "ros2msg", data }));
    }
    channelIds.push(
      await writer.registerChannel({
        topic: t.topic,
        schemaId: schemaIds.get(t.type),
        messageEncoding: "cdr",
        metadata: new Map([["offered_qos_profiles", QOS]]),
      }),
    );
  }
  for (const m of interleave(topics)) {
    await writer.addMessage({
      channelId: channelIds[m.c],
      sequence: m.seq,
      logTime: m.logTime,
      publishTime: m.logTime, // rosbag2 stores the receive time in both
      data: m.data,
    });
  }
  await writer.end();
  writeFileSync(resolve(HERE, file), buffer.get());
}

// ---------------------------------------------------------------------------
// rosbag2 sqlite3 storage, ROS 2 Humble layout (schema version 3).

function writeDb3(dir, topics) {
  const bagDir = join(HERE, dir);
  rmSync(bagDir, { recursive: true, force: true }); // a stale .db3 would be appended to
  mkdirSync(bagDir);
  const dbName = `${dir}_0.db3`;
  const messages = interleave(topics);
  const first = messages[0].logTime;
  const last = messages[messages.length - 1].logTime;

  // metadata.yaml as rosbag2 Humble's yaml-cpp emitter lays it out (version 5).
  const yaml = `rosbag2_bagfile_information:
  version: 5
  storage_identifier: sqlite3
  duration:
    nanoseconds: ${last - first}
  starting_time:
    nanoseconds_since_epoch: ${first}
  message_count: ${messages.length}
  topics_with_message_count:
${topics
  .map(
    (t) => `    - topic_metadata:
        name: ${t.topic}
        type: ${t.type}
        serialization_format: cdr
        offered_qos_profiles: ${JSON.stringify(QOS)}
      message_count: ${t.messages.length}`,
  )
  .join("\n")}
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - ${dbName}
  files:
    - path: ${dbName}
      starting_time:
        nanoseconds_since_epoch: ${first}
      duration:
        nanoseconds: ${last - first}
      message_count: ${messages.length}
`;
  writeFileSync(join(bagDir, "metadata.yaml"), yaml);

  const db = new Database(join(bagDir, dbName));
  db.pragma("journal_mode = MEMORY"); // as rosbag2 does; also leaves no -journal file
  db.exec(`
    CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
    CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
    CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
    CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
    CREATE INDEX timestamp_idx ON messages (timestamp ASC);
  `);
  db.defaultSafeIntegers(true); // timestamps exceed 2^53: bind them as BigInt
  db.transaction(() => {
    db.prepare("INSERT INTO schema(schema_version, ros_distro) VALUES (3, 'humble')").run();
    // Humble's sqlite plugin also keeps a copy of metadata.yaml in the db.
    db.prepare("INSERT INTO metadata(metadata_version, metadata) VALUES (5, ?)").run(yaml);
    const addTopic = db.prepare(
      "INSERT INTO topics(id, name, type, serialization_format, offered_qos_profiles) VALUES (?, ?, ?, 'cdr', ?)",
    );
    topics.forEach((t, c) => addTopic.run(BigInt(c + 1), t.topic, t.type, QOS));
    const addMsg = db.prepare("INSERT INTO messages(topic_id, timestamp, data) VALUES (?, ?, ?)");
    for (const m of messages) addMsg.run(BigInt(m.c + 1), m.logTime, Buffer.from(m.data));
  })();
  db.close();
}

// ---------------------------------------------------------------------------
// The CSV the C++ test compares against: URDF joint order, JS shortest round-trip
// number formatting (strtod gives back the identical double). String(-0) is "0",
// so -0 (dq_joint2 at t = 0) is written "-0" to keep the CSV bit-identical too.

const num = (x) => (Object.is(x, -0) ? "-0" : String(x));

function writeCsv(file) {
  const rows = ["t,q_joint1,q_joint2,dq_joint1,dq_joint2,tau_joint1,tau_joint2"];
  for (const s of SAMPLES) rows.push([s.t, s.q1, s.q2, s.dq1, s.dq2, s.tau1, s.tau2].map(num).join(","));
  writeFileSync(join(HERE, file), rows.join("\n") + "\n");
}

// ---------------------------------------------------------------------------

await zstd.isLoaded; // the wasm module loads asynchronously

// --large N OUT: the benchmark's bag, 7 joints named like a 7-DoF arm's, smooth motion.
if (process.argv[2] === "--large") {
  const count = Number(process.argv[3]);
  const joints = ["j1", "j2", "j3", "j4", "j5", "j6", "j7"];
  const messages = range(count).map((i) => {
    const t = i / 1000;
    const v = joints.map((_, k) => Math.sin(0.3 * (k + 1) * t + k));
    return {
      logTime: recvNs(i),
      data: cdr("sensor_msgs/msg/JointState", {
        header: { stamp: toTime(stampNs(i)), frame_id: "" },
        name: joints,
        position: v,
        velocity: v.map((x, k) => 0.3 * (k + 1) * x),
        effort: v.map((x, k) => 10 * x + k),
      }),
    };
  });
  const topic = { topic: "/joint_states", type: "sensor_msgs/msg/JointState", messages };
  await writeMcap(resolve(process.cwd(), process.argv[4]), [topic], { compression: "zstd", chunkSize: 1024 * 1024 });
  console.log(`wrote ${count} messages to ${process.argv[4]}`);
  process.exit(0);
}

const FULL = [TOPIC_JOINT_STATES, TOPIC_CHATTER, TOPIC_NAN, TOPIC_BACKWARDS];
await writeMcap("planar2_zstd.mcap", FULL, { compression: "zstd" });
await writeMcap("planar2_lz4.mcap", FULL, { compression: "lz4" });
await writeMcap("planar2_plain.mcap", [TOPIC_JOINT_STATES], { useChunks: false });
await writeMcap("planar2_split.mcap", [TOPIC_ARM_POSITIONS, TOPIC_ARM_EFFORTS]);
writeDb3("planar2_db3", [TOPIC_JOINT_STATES, TOPIC_CHATTER]);
writeCsv("planar2.csv");

// Fuzz seeds: a few messages each, so libFuzzer's mutations stay near valid bags.
const SEEDS = "../../../fuzz/seeds";
mkdirSync(join(HERE, SEEDS, "fuzz_mcap"), { recursive: true });
mkdirSync(join(HERE, SEEDS, "fuzz_joint_state_cdr"), { recursive: true });
const tiny = { ...TOPIC_JOINT_STATES, messages: TOPIC_JOINT_STATES.messages.slice(0, 3) };
const tinyChatter = { ...TOPIC_CHATTER, messages: TOPIC_CHATTER.messages.slice(0, 1) };
await writeMcap(`${SEEDS}/fuzz_mcap/tiny_zstd.mcap`, [tiny, tinyChatter], { compression: "zstd", chunkSize: 256 });
await writeMcap(`${SEEDS}/fuzz_mcap/tiny_lz4.mcap`, [tiny], { compression: "lz4", chunkSize: 256 });
await writeMcap(`${SEEDS}/fuzz_mcap/tiny_plain.mcap`, [tiny], { useChunks: false });
writeFileSync(join(HERE, SEEDS, "fuzz_joint_state_cdr", "message0.cdr"), TOPIC_JOINT_STATES.messages[0].data);
writeFileSync(join(HERE, SEEDS, "fuzz_joint_state_cdr", "efforts_only.cdr"), TOPIC_ARM_EFFORTS.messages[0].data);
console.log("wrote planar2_{zstd,lz4,plain,split}.mcap, planar2_db3/, planar2.csv and the fuzz seeds");
