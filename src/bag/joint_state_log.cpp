#include "gpcomp/bag/joint_state_log.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "gpcomp/bag/joint_state.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/table.hpp"

namespace gpcomp::bag {
namespace {

constexpr std::size_t kNone = static_cast<std::size_t>(-1);
enum Quantity : std::size_t { kPosition, kVelocity, kEffort, kQuantities };
constexpr const char* kQuantityNames[kQuantities] = {"position", "velocity", "effort"};
constexpr const char* kColumnPrefix[kQuantities] = {"q", "dq", "tau"};

// One quantity of one joint over time, from the one topic that carries it.
struct Series {
  std::size_t topic = kNone;
  std::vector<std::int64_t> time;
  std::vector<double> value;
  std::vector<std::size_t> message;  // message numbers within the topic
};

struct Joint {
  std::string name;
  Series series[kQuantities];
};

std::string place(const BagMessages& bag, std::size_t topic, std::size_t number) {
  return bag.source + ":" + bag.topics[topic].name + ":" + std::to_string(number);
}

std::string topic_list(const BagMessages& bag) {
  std::string out;
  for (const Topic& t : bag.topics) {
    out += (out.empty() ? "" : ", ") + t.name + " (" + (t.type.empty() ? "no type" : t.type) + ", " +
           std::to_string(t.messages) + " messages)";
  }
  return out.empty() ? "none" : out;
}

std::size_t checked_topic(const BagMessages& bag, const std::string& name) {
  for (std::size_t i = 0; i < bag.topics.size(); ++i) {
    const Topic& t = bag.topics[i];
    if (t.name != name) continue;
    if (t.type != kJointStateType) {
      throw Error(ErrorCode::bad_log, bag.source + ": topic " + name + " carries " + (t.type.empty() ? "messages of no type" : t.type) +
                                          ", not " + kJointStateType);
    }
    if (t.serialization != "cdr") {
      throw Error(ErrorCode::bad_log, bag.source + ": topic " + name + " is serialised as '" + t.serialization + "', not cdr");
    }
    if (t.messages == 0) throw Error(ErrorCode::too_few_rows, bag.source + ": topic " + name + " has no messages");
    return i;
  }
  throw Error(ErrorCode::missing_column, bag.source + ": no topic " + name + " (the bag has " + topic_list(bag) + ")");
}

class SeriesBuilder {
 public:
  SeriesBuilder(const BagMessages& bag, TimeSource time) : bag_(bag), time_source_(time) {}

  // Every message of `topic`: each quantity a message carries goes to its joint's series, unless
  // an earlier topic carries that quantity of that joint.
  void add_topic(std::size_t topic) {
    for (const Message& m : bag_.messages) {
      if (m.topic != topic) continue;
      decode_joint_state(bag_.bytes(m), place(bag_, topic, m.number), message_);
      if (message_.name != names_) map_names(topic, m.number);
      const std::int64_t time = time_source_ == TimeSource::header ? message_.stamp_ns : m.receive_time_ns;
      const std::vector<double>* values[kQuantities] = {&message_.position, &message_.velocity, &message_.effort};
      for (std::size_t k = 0; k < names_.size(); ++k) {
        for (std::size_t q = 0; q < kQuantities; ++q) {
          if (values[q]->empty()) continue;
          Series& s = joints_[index_[k]].series[q];
          if (s.topic == kNone) s.topic = topic;
          if (s.topic != topic) continue;
          if (!s.time.empty() && time <= s.time.back()) time_error(topic, m.number, s, time);
          s.time.push_back(time);
          s.value.push_back((*values[q])[k]);
          s.message.push_back(m.number);
        }
      }
    }
  }

  std::vector<Joint>& joints() { return joints_; }

 private:
  void map_names(std::size_t topic, std::size_t number) {
    names_ = message_.name;
    index_.clear();
    for (const std::string& name : names_) {
      auto [it, added] = by_name_.try_emplace(name, joints_.size());
      if (added) {
        joints_.push_back(Joint{name, {}});
        seen_.push_back(false);
      }
      if (seen_[it->second]) {
        throw Error(ErrorCode::bad_log, place(bag_, topic, number) + ": joint " + name + " appears twice in one message");
      }
      seen_[it->second] = true;
      index_.push_back(it->second);
    }
    for (const std::size_t j : index_) seen_[j] = false;
  }

  [[noreturn]] void time_error(std::size_t topic, std::size_t number, const Series& s, std::int64_t time) const {
    const char* which = time_source_ == TimeSource::header ? "header stamp" : "receive time";
    const std::int64_t step = time - s.time.back();
    throw Error(ErrorCode::bad_time,
                place(bag_, topic, number) + ": the " + which + (step == 0 ? " repeats that of" : " goes back " + std::to_string(-step) + " ns from") +
                    " message " + std::to_string(s.message.back()) + " (a clock that stepped back" +
                    (time_source_ == TimeSource::header ? "? --time-source receive takes the recorder's time)" : ")"));
  }

  const BagMessages& bag_;
  TimeSource time_source_;
  JointState message_;
  std::vector<std::string> names_;   // of the last message
  std::vector<std::size_t> index_;   // joints_ index of each of names_
  std::unordered_map<std::string, std::size_t> by_name_;
  std::vector<Joint> joints_;        // in the order first met
  std::vector<bool> seen_;           // per joint, while one message's names are mapped
};

std::string comma_list(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

std::string joint_list(const std::vector<Joint>& joints) {
  std::vector<std::string> names;
  for (const Joint& j : joints) names.push_back(j.name);
  return names.empty() ? "none" : comma_list(names);
}

void check_finite(const BagMessages& bag, const Joint& joint, std::size_t q) {
  const Series& s = joint.series[q];
  for (std::size_t i = 0; i < s.value.size(); ++i) {
    if (!std::isfinite(s.value[i])) {
      throw Error(ErrorCode::non_finite, place(bag, s.topic, s.message[i]) + ": joint " + joint.name + "'s " + kQuantityNames[q] +
                                             " is " + (std::isnan(s.value[i]) ? "NaN" : "infinite"));
    }
  }
}

// A step between two samples of a series longer than this many times its median step is a gap
// that interpolation must not bridge (as build_residuals' default max_gap).
constexpr double kMaxGap = 2.0;

double median_step(const std::vector<std::int64_t>& time) {
  if (time.size() < 2) return 0.0;
  std::vector<std::int64_t> steps;
  for (std::size_t i = 1; i < time.size(); ++i) steps.push_back(time[i] - time[i - 1]);
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  return static_cast<double>(steps[steps.size() / 2]);
}

// Quantity q of `joint` at the times `rows`: exact where a time matches, else linear between
// neighbours (a gap refused); NaN outside the series' range (those rows are then left out).
std::vector<double> resample(const BagMessages& bag, const Joint& joint, std::size_t q, const Series& rows) {
  const Series& s = joint.series[q];
  std::vector<double> out(rows.time.size(), std::nan(""));
  const double gap = kMaxGap * median_step(s.time);
  std::size_t k = 0;
  for (std::size_t r = 0; r < rows.time.size(); ++r) {
    const std::int64_t t = rows.time[r];
    while (k + 1 < s.time.size() && s.time[k + 1] <= t) ++k;
    if (s.time[k] == t) {
      out[r] = s.value[k];
    } else if (s.time[k] < t && k + 1 < s.time.size()) {
      const double step = static_cast<double>(s.time[k + 1] - s.time[k]);
      if (step > gap) {
        throw Error(ErrorCode::bad_time, place(bag, s.topic, s.message[k + 1]) + ": joint " + joint.name + "'s " + kQuantityNames[q] +
                                             " has a gap of " + std::to_string(step / 1e6) + " ms since message " + std::to_string(s.message[k]) +
                                             ", more than twice its median step: no value at the time of " +
                                             place(bag, rows.topic, rows.message[r]));
      }
      out[r] = s.value[k] + (static_cast<double>(t - s.time[k]) / step) * (s.value[k + 1] - s.value[k]);
    }
  }
  return out;
}

std::vector<const Joint*> joints_in_use(const BagMessages& bag, const std::vector<Joint>& found, const JointStateLogOptions& options,
                                        JointStateLog& log);
void fill_table(const BagMessages& bag, const std::vector<const Joint*>& used, JointStateLog& log);

}  // namespace

const char* time_source_name(TimeSource source) noexcept { return source == TimeSource::header ? "header" : "receive"; }

TimeSource time_source_from_name(const std::string& name) {
  if (name == "header") return TimeSource::header;
  if (name == "receive") return TimeSource::receive;
  throw Error(ErrorCode::usage, "time source '" + name + "': expected header (the message's stamp) or receive (the recorder's time)");
}

JointStateLog joint_state_log(const BagMessages& bag, const JointStateLogOptions& options) {
  if (options.topics.empty()) throw Error(ErrorCode::usage, "joint_state_log: no topic");
  for (std::size_t i = 0; i < options.topics.size(); ++i) {
    if (std::find(options.topics.begin(), options.topics.begin() + static_cast<std::ptrdiff_t>(i), options.topics[i]) !=
        options.topics.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw Error(ErrorCode::usage, "joint_state_log: topic " + options.topics[i] + " twice");
    }
  }
  SeriesBuilder builder(bag, options.time);
  for (const std::string& topic : options.topics) builder.add_topic(checked_topic(bag, topic));
  std::vector<Joint>& found = builder.joints();

  JointStateLog log;
  log.topics = bag.topics;
  const std::vector<const Joint*> used = joints_in_use(bag, found, options, log);
  fill_table(bag, used, log);
  return log;
}

namespace {

// The joints asked for (or all with positions), checked; log.other_joints and log.velocity set.
std::vector<const Joint*> joints_in_use(const BagMessages& bag, const std::vector<Joint>& found, const JointStateLogOptions& options,
                                        JointStateLog& log) {
  std::vector<const Joint*> used;
  if (options.joints.empty()) {
    for (const Joint& j : found) {
      if (!j.series[kPosition].time.empty()) used.push_back(&j);
    }
  } else {
    for (const std::string& name : options.joints) {
      const auto it = std::find_if(found.begin(), found.end(), [&](const Joint& j) { return j.name == name; });
      if (it == found.end() || it->series[kPosition].time.empty()) {
        throw Error(ErrorCode::missing_column, bag.source + ": joint " + name + " has no positions in the JointState messages (joints there: " +
                                                   joint_list(found) + ")");
      }
      used.push_back(&*it);
    }
  }
  if (used.empty()) throw Error(ErrorCode::too_few_rows, bag.source + ": the JointState messages hold no joint positions");
  for (const Joint& j : found) {
    if (std::find(used.begin(), used.end(), &j) == used.end()) log.other_joints.push_back(j.name);
  }
  log.velocity = std::all_of(used.begin(), used.end(), [](const Joint* j) { return !j->series[kVelocity].time.empty(); });
  for (const Joint* j : used) {
    if (j->series[kEffort].time.empty()) {
      throw Error(ErrorCode::missing_column, bag.source + ": joint " + j->name + " has no efforts on " +
                                                 comma_list(options.topics) +
                                                 " (another topic may carry them: name it with the first)");
    }
    for (std::size_t q = 0; q < kQuantities; ++q) {
      if (q != kVelocity || log.velocity) check_finite(bag, *j, q);
    }
  }
  return used;
}

// log.table, log.joints and log.start_ns from the joints' series.
void fill_table(const BagMessages& bag, const std::vector<const Joint*>& used, JointStateLog& log) {
  // Columns t, q_*, dq_*, tau_* at the first joint's position times.
  const Series& rows = used.front()->series[kPosition];
  std::vector<std::string> names{kTimeColumn};
  std::vector<std::vector<double>> columns;
  for (std::size_t q = 0; q < kQuantities; ++q) {
    if (q == kVelocity && !log.velocity) continue;
    for (const Joint* j : used) {
      names.push_back(table::joint_column(kColumnPrefix[q], j->name));
      columns.push_back(resample(bag, *j, q, rows));
    }
  }
  for (const Joint* j : used) log.joints.push_back(j->name);
  std::vector<std::size_t> kept;
  for (std::size_t r = 0; r < rows.time.size(); ++r) {
    if (std::all_of(columns.begin(), columns.end(), [&](const std::vector<double>& c) { return !std::isnan(c[r]); })) kept.push_back(r);
  }
  if (kept.empty()) {
    throw Error(ErrorCode::too_few_rows, bag.source + ": no time at which every joint's position, velocity and effort are known");
  }
  log.start_ns = rows.time[kept.front()];
  log.table.path = bag.source + ":" + bag.topics[rows.topic].name;
  log.table.column_names = names;
  log.table.values.resize(static_cast<Eigen::Index>(kept.size()), static_cast<Eigen::Index>(names.size()));
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    log.table.values(row, 0) = static_cast<double>(rows.time[kept[i]] - log.start_ns) / 1e9;
    for (std::size_t c = 0; c < columns.size(); ++c) log.table.values(row, static_cast<Eigen::Index>(c + 1)) = columns[c][kept[i]];
    log.table.line_numbers.push_back(rows.message[kept[i]]);
  }
}

}  // namespace

JointStateLog read_joint_state_log(const std::string& path, const JointStateLogOptions& options) {
  return joint_state_log(read_bag(path, options.topics), options);
}

table::CsvColumns select_columns(const JointStateLog& log, const std::vector<std::string>& names) {
  table::CsvColumns out;
  out.path = log.table.path;
  out.line_numbers = log.table.line_numbers;
  out.column_names = names;
  out.values.resize(log.table.rows(), static_cast<Eigen::Index>(names.size()));
  for (std::size_t j = 0; j < names.size(); ++j) {
    const auto found = log.table.index_of(names[j]);
    if (!found) {
      std::string have;
      for (const auto& n : log.table.column_names) have += (have.empty() ? "" : ", ") + n;
      throw Error(ErrorCode::missing_column, log.table.path + ": no column " + names[j] + " (the bag gives " + have + ")");
    }
    out.values.col(static_cast<Eigen::Index>(j)) = log.table.values.col(static_cast<Eigen::Index>(*found));
  }
  return out;
}

}  // namespace gpcomp::bag
