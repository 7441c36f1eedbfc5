// What the storage readers fill: the bag's topics (one entry per name, in the order first met)
// and the selected topics' messages with their bytes, numbered within their topic.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "gpcomp/bag/bag.hpp"

namespace gpcomp::bag::detail {

class BagBuilder {
 public:
  BagBuilder(std::string source, std::vector<std::string> selected) : selected_(std::move(selected)) {
    out_.source = std::move(source);
  }

  // The index of topic `name`, added when new (a repeated name keeps its first type).
  std::size_t topic(const std::string& name, const std::string& type, const std::string& serialization) {
    for (std::size_t i = 0; i < out_.topics.size(); ++i) {
      if (out_.topics[i].name == name) return i;
    }
    out_.topics.push_back(Topic{name, type, serialization, 0});
    wanted_.push_back(std::find(selected_.begin(), selected_.end(), name) != selected_.end());
    return out_.topics.size() - 1;
  }

  void message(std::size_t topic, std::int64_t receive_time_ns, std::string_view bytes) {
    const std::size_t number = ++out_.topics[topic].messages;
    if (!wanted_[topic]) return;
    out_.messages.push_back(Message{topic, number, receive_time_ns, out_.data.size(), bytes.size()});
    out_.data.append(bytes);
  }

  BagMessages finish() { return std::move(out_); }

 private:
  std::vector<std::string> selected_;
  std::vector<bool> wanted_;  // per topic
  BagMessages out_;
};

// The storage readers (mcap_storage.cpp, sqlite_storage.cpp).
void read_mcap(std::string_view bytes, const std::string& source, BagBuilder& out);
void read_sqlite(const std::string& path, BagBuilder& out);

}  // namespace gpcomp::bag::detail
