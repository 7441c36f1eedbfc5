// check_fixtures.mjs: reads the fixtures written by make_fixtures.mjs back and
// checks them against planar2.csv, using decoders other than the writers where
// possible: @foxglove/wasm-lz4 (not lz4js) for lz4, and /usr/bin/zstd and
// /usr/bin/lz4 when present as a third opinion on every chunk; a hand-written
// CDR walker besides @foxglove/rosmsg2-serialization's MessageReader.
//
// Run:  cd tests/data/bags && npm ci && node check_fixtures.mjs   (exit 1 on any mismatch)

import { readFileSync, existsSync } from "node:fs";
import { spawnSync } from "node:child_process";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

import { McapStreamReader, McapIndexedReader, TempBuffer } from "@mcap/core";
import { parse as parseMsgDef } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import zstd from "@foxglove/wasm-zstd";
import lz4 from "@foxglove/wasm-lz4";
import Database from "better-sqlite3";

const HERE = dirname(fileURLToPath(import.meta.url));
let failures = 0;
let passes = 0;
function check(ok, what) {
  if (ok) passes++;
  else {
    failures++;
    console.log(`FAIL: ${what}`);
  }
}

await zstd.isLoaded;
await lz4.isLoaded;
const DECOMPRESS = {
  zstd: (buf, size) => zstd.decompress(buf, Number(size)),
  lz4: (buf, size) => lz4(buf, Number(size)),
};

// Expected values: the CSV (Number() parses "-0" back to -0).
const csv = readFileSync(join(HERE, "planar2.csv"), "utf8").trim().split("\n");
check(csv[0] === "t,q_joint1,q_joint2,dq_joint1,dq_joint2,tau_joint1,tau_joint2", "csv header");
const ROWS = csv.slice(1).map((l) => l.split(",").map(Number));
check(ROWS.length === 400, "csv has 400 rows");

const FIRST_STAMP_NS = 1_700_000_000_900_000_000n;
const stampNs = (i) => FIRST_STAMP_NS + BigInt(i) * 1_000_000n;
const recvNs = (i) => stampNs(i) + 300_000n + BigInt(i % 7) * 10_000n;
const nsOf = (stamp) => BigInt(stamp.sec) * 1_000_000_000n + BigInt(stamp.nanosec);
const same = (a, b) => a.length === b.length && a.every((x, k) => Object.is(x, b[k]));
const NAMES = ["gripper", "joint2", "joint1"];

// Checks one decoded JointState against CSV row i; `parts` says which arrays are filled.
function checkJointState(where, i, msg, { parts = "pve", stamp = stampNs(i), tau1 } = {}) {
  const [t, q1, q2, dq1, dq2, t1, t2] = ROWS[i];
  // t as the C++ reader computes it must equal the CSV's t (except where the stamp was altered).
  if (stamp === stampNs(i)) check(Object.is(Number(nsOf(msg.header.stamp) - FIRST_STAMP_NS) / 1e9, t), `${where} #${i} t`);
  check(nsOf(msg.header.stamp) === stamp, `${where} #${i} stamp`);
  check(msg.header.frame_id === "" && same(msg.name, NAMES), `${where} #${i} frame_id/names`);
  check(same(Array.from(msg.position), parts.includes("p") ? [0.01, q2, q1] : []), `${where} #${i} position`);
  check(same(Array.from(msg.velocity), parts.includes("v") ? [0, dq2, dq1] : []), `${where} #${i} velocity`);
  check(same(Array.from(msg.effort), parts.includes("e") ? [0, t2, tau1 ?? t1] : []), `${where} #${i} effort`);
}

// What each topic should hold, per message index.
const EXPECT = {
  "/joint_states": { count: 400, check: (w, i, m) => checkJointState(w, i, m) },
  "/joint_states_nan": { count: 50, check: (w, i, m) => checkJointState(w, i, m, i === 20 ? { tau1: NaN } : {}) },
  "/joint_states_backwards": {
    count: 50,
    check: (w, i, m) => checkJointState(w, i, m, i === 30 ? { stamp: stampNs(29) - 5_000_000n } : {}),
  },
  "/chatter": { count: 5, check: (w, i, m) => check(m.data === `hello ${i}`, `${w} #${i} data`) },
  "/arm/positions": { count: 200, check: (w, i, m) => checkJointState(w, i, m, { parts: "pv" }) },
  "/arm/efforts": { count: 200, check: (w, i, m) => checkJointState(w, i, m, { parts: "e" }) },
};
const recvOf = (topic, i) =>
  topic === "/chatter" ? FIRST_STAMP_NS + BigInt(i) * 80_000_000n + 150_000n : recvNs(i) + (topic === "/arm/efforts" ? 20_000n : 0n);

// Decompresses a chunk with the Debian CLI tool, if installed.
function cliDecompress(compression, bytes) {
  const tool = { zstd: "/usr/bin/zstd", lz4: "/usr/bin/lz4" }[compression];
  if (!tool || !existsSync(tool)) return undefined;
  const r = spawnSync(tool, ["-d", "-c"], { input: bytes, maxBuffer: 1 << 26 });
  return r.status === 0 ? new Uint8Array(r.stdout) : null;
}

async function checkMcap(file, topics, { chunked, compression }) {
  const bytes = readFileSync(join(HERE, file));
  const reader = new McapStreamReader({ includeChunks: true, decompressHandlers: DECOMPRESS });
  reader.append(bytes);
  const kinds = new Map();
  const schemas = new Map();
  const channels = new Map();
  const perTopic = new Map();
  let header;
  let afterDataEnd = [];
  let seenDataEnd = false;
  let cliChecked = 0;
  for (let rec; (rec = reader.nextRecord()); ) {
    kinds.set(rec.type, (kinds.get(rec.type) ?? 0) + 1);
    if (seenDataEnd) afterDataEnd.push(rec.type);
    if (rec.type === "DataEnd") seenDataEnd = true;
    if (rec.type === "Header") header = rec;
    if (rec.type === "Schema") schemas.set(rec.id, rec);
    if (rec.type === "Channel") channels.set(rec.id, rec);
    if (rec.type === "Chunk") {
      check(rec.compression === compression, `${file} chunk compression ${rec.compression}`);
      if (compression) {
        const viaCli = cliDecompress(compression, rec.records);
        const viaWasm = DECOMPRESS[compression](rec.records, rec.uncompressedSize);
        if (viaCli !== undefined) {
          check(viaCli !== null && Buffer.compare(viaCli, viaWasm) === 0, `${file} chunk: CLI and wasm decoders agree`);
          cliChecked++;
        }
      }
    }
    if (rec.type === "Message") {
      const ch = channels.get(rec.channelId);
      const sc = schemas.get(ch.schemaId);
      if (!perTopic.has(ch.topic)) {
        const text = new TextDecoder().decode(sc.data);
        perTopic.set(ch.topic, { reader: new MessageReader(parseMsgDef(text, { ros2: true })), n: 0 });
        check(sc.encoding === "ros2msg" && ch.messageEncoding === "cdr", `${file} ${ch.topic} encodings`);
        check(ch.metadata.get("offered_qos_profiles")?.startsWith("- history: 3"), `${file} ${ch.topic} qos`);
      }
      const t = perTopic.get(ch.topic);
      const i = t.n++;
      check(same(Array.from(rec.data.subarray(0, 4)), [0, 1, 0, 0]), `${file} ${ch.topic} #${i} CDR_LE header`);
      check(rec.logTime === recvOf(ch.topic, i) && rec.publishTime === rec.logTime, `${file} ${ch.topic} #${i} log time`);
      EXPECT[ch.topic].check(`${file} ${ch.topic}`, i, t.reader.readMessage(rec.data));
    }
  }
  check(reader.done(), `${file} read to the end`);
  check(header.profile === "ros2", `${file} profile`);
  check(same([...perTopic.keys()].sort(), [...topics].sort()), `${file} topics`);
  for (const [topic, t] of perTopic) check(t.n === EXPECT[topic].count, `${file} ${topic} count ${t.n}`);
  check((kinds.get("Chunk") ?? 0) > (chunked ? 1 : -1) && (chunked || !kinds.has("Chunk")), `${file} chunking`);

  let summary = "";
  if (chunked) {
    // The indexed path: summary section, ChunkIndex records and Statistics.
    const ix = await McapIndexedReader.Initialize({ readable: new TempBuffer(bytes), decompressHandlers: DECOMPRESS });
    let n = 0;
    for await (const m of ix.readMessages()) n += m ? 1 : 0;
    const total = [...perTopic.values()].reduce((a, t) => a + t.n, 0);
    check(n === total && Number(ix.statistics.messageCount) === total, `${file} indexed read count`);
    check(ix.chunkIndexes.length === kinds.get("Chunk"), `${file} chunk index count`);
    summary = `, indexed reader: ${ix.chunkIndexes.length} chunk indexes, statistics.messageCount ${ix.statistics.messageCount}`;
  }
  const summaryKinds = [...new Set(afterDataEnd)].join(",");
  console.log(
    `${file}: library ${header.library}, profile ${header.profile}, ${kinds.get("Chunk") ?? 0} chunks` +
      ` (${compression || "uncompressed"}), ${kinds.get("Message")} messages, summary: ${summaryKinds}${summary}` +
      (cliChecked ? `, ${cliChecked} chunks cross-checked with /usr/bin/${compression}` : ""),
  );
}

// A hand-written walk of message 0 of /joint_states, printing each field's offset.
// Alignment is relative to the byte after the 4-byte encapsulation header.
function walkJointState(data) {
  const dv = new DataView(data.buffer, data.byteOffset, data.byteLength);
  const rows = [];
  let o = 4;
  const align = (n) => {
    while ((o - 4) % n) o++;
  };
  const u32 = (what) => {
    align(4);
    const v = dv.getUint32(o, true);
    rows.push([o, 4, what, v]);
    o += 4;
    return v;
  };
  const str = (what) => {
    const len = u32(`${what} length (incl. NUL)`);
    const s = new TextDecoder().decode(data.subarray(o, o + len - 1));
    rows.push([o, len, `${what} bytes`, JSON.stringify(s)]);
    o += len;
    return s;
  };
  const f64seq = (what) => {
    const n = u32(`${what} count`);
    align(8);
    const v = [];
    const at = o;
    for (let k = 0; k < n; k++, o += 8) v.push(dv.getFloat64(o, true));
    rows.push([at, 8 * n, `${what} float64[${n}]`, v.join(", ")]);
    return v;
  };
  rows.push([0, 4, "encapsulation", Array.from(data.subarray(0, 4), (b) => b.toString(16).padStart(2, "0")).join(" ")]);
  const sec = u32("stamp.sec (int32)");
  const nanosec = u32("stamp.nanosec (uint32)");
  const frame = str("frame_id");
  const n = u32("name count");
  const names = [];
  for (let k = 0; k < n; k++) names.push(str(`name[${k}]`));
  const position = f64seq("position");
  const velocity = f64seq("velocity");
  const effort = f64seq("effort");
  rows.push([o, 0, "end", `total ${data.byteLength} bytes`]);
  return { rows, msg: { header: { stamp: { sec, nanosec }, frame_id: frame }, name: names, position, velocity, effort }, end: o };
}

function hexdump(data, n) {
  const out = [];
  for (let o = 0; o < Math.min(n, data.length); o += 16)
    out.push(`${o.toString(16).padStart(4, "0")}  ${Array.from(data.subarray(o, Math.min(o + 16, n)), (b) => b.toString(16).padStart(2, "0")).join(" ")}`);
  return out.join("\n");
}

function checkDb3() {
  const dir = join(HERE, "planar2_db3");
  const db = new Database(join(dir, "planar2_db3_0.db3"), { readonly: true });
  db.defaultSafeIntegers(true);
  const tables = db.prepare("SELECT name FROM sqlite_master ORDER BY name").all().map((r) => r.name);
  check(same(tables, ["messages", "metadata", "schema", "timestamp_idx", "topics"]), `db3 tables ${tables}`);
  const schema = db.prepare("SELECT * FROM schema").get();
  check(schema.schema_version === 3n && schema.ros_distro === "humble", "db3 schema row");
  const yaml = readFileSync(join(dir, "metadata.yaml"), "utf8");
  check(db.prepare("SELECT metadata FROM metadata").get().metadata === yaml, "db3 metadata row = metadata.yaml");
  check(/version: 5\n  storage_identifier: sqlite3\n/.test(yaml) && /message_count: 405\n/.test(yaml), "metadata.yaml header");
  const topics = db.prepare("SELECT * FROM topics ORDER BY id").all();
  check(same(topics.map((t) => `${t.id}:${t.name}:${t.type}:${t.serialization_format}`), [
    "1:/joint_states:sensor_msgs/msg/JointState:cdr",
    "2:/chatter:std_msgs/msg/String:cdr",
  ]), "db3 topics");
  // The db3 has no schemas in Humble, so the readers come from the .msg text in the MCAP.
  const ix = new McapStreamReader();
  ix.append(readFileSync(join(HERE, "planar2_plain.mcap")));
  let jsDef;
  for (let r; (r = ix.nextRecord()); ) if (r.type === "Schema") jsDef = new TextDecoder().decode(r.data);
  const readers = {
    1: new MessageReader(parseMsgDef(jsDef, { ros2: true })),
    2: new MessageReader(parseMsgDef("string data", { ros2: true })),
  };
  const count = { 1: 0, 2: 0 };
  let prev = -1n;
  let first;
  for (const row of db.prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id").iterate()) {
    const tid = Number(row.topic_id);
    const topic = tid === 1 ? "/joint_states" : "/chatter";
    const i = count[tid]++;
    check(row.timestamp > prev && row.timestamp === recvOf(topic, i), `db3 ${topic} #${i} timestamp`);
    prev = row.timestamp;
    EXPECT[topic].check(`db3 ${topic}`, i, readers[tid].readMessage(row.data));
    if (tid === 1 && i === 0) first = new Uint8Array(row.data);
  }
  check(count[1] === 400 && count[2] === 5, "db3 message counts");
  db.close();
  console.log(`planar2_db3: tables ${tables.join(",")}, schema ${schema.schema_version}/${schema.ros_distro}, ${count[1]} + ${count[2]} messages`);
  return first;
}

await checkMcap("planar2_zstd.mcap", ["/joint_states", "/chatter", "/joint_states_nan", "/joint_states_backwards"], { chunked: true, compression: "zstd" });
await checkMcap("planar2_lz4.mcap", ["/joint_states", "/chatter", "/joint_states_nan", "/joint_states_backwards"], { chunked: true, compression: "lz4" });
await checkMcap("planar2_plain.mcap", ["/joint_states"], { chunked: false, compression: "" });
await checkMcap("planar2_split.mcap", ["/arm/positions", "/arm/efforts"], { chunked: true, compression: "" });
const first = checkDb3();

// Message 0, byte by byte.
const walked = walkJointState(first);
check(walked.end === first.length, "hand walk consumed the whole message");
checkJointState("hand-walked db3 /joint_states", 0, walked.msg);
console.log(`\n/joint_states message 0 (${first.length} bytes), first 64 bytes:\n${hexdump(first, 64)}`);
for (const [off, len, what, val] of walked.rows) console.log(`  @${String(off).padStart(3)} +${String(len).padEnd(2)} ${what}: ${val}`);

console.log(`\n${passes} passed, ${failures} failed`);
process.exit(failures ? 1 : 0);
