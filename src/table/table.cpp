#include "gpcomp/table/table.hpp"

#include <algorithm>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::table {
namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_letter(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }

// A joint column's parts: quantity "q" and number "1" of "q_1", "q1" or a bare "q" (bare set).
struct JointColumnParts {
  std::string_view quantity;
  std::string_view number;
  bool bare = false;
};

std::optional<JointColumnParts> joint_column_parts(std::string_view name) {
  std::size_t digits = 0;
  while (digits < name.size() && is_digit(name[name.size() - 1 - digits])) ++digits;
  if (digits == 0) {
    if (name.empty() || !is_letter(name.back())) return std::nullopt;
    return JointColumnParts{name, "1", true};
  }
  const std::string_view number = name.substr(name.size() - digits);
  if (number.front() == '0') return std::nullopt;  // "x_01", "q0": not a joint number
  std::string_view quantity = name.substr(0, name.size() - digits);
  if (quantity.ends_with('_')) quantity.remove_suffix(1);
  if (quantity.empty() || !is_letter(quantity.back())) return std::nullopt;
  return JointColumnParts{quantity, number, false};
}

bool contains(const std::vector<std::string>& names, std::string_view name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

std::optional<std::size_t> Table::index_of(std::string_view name) const {
  const auto found = std::find(column_names.begin(), column_names.end(), name);
  if (found == column_names.end()) return std::nullopt;
  return static_cast<std::size_t>(found - column_names.begin());
}

Eigen::Ref<const Eigen::VectorXd> Table::column(std::string_view name) const {
  const std::optional<std::size_t> at = find_column(column_names, name);
  if (!at) {
    std::string existing;
    for (const auto& n : column_names) existing += (existing.empty() ? "" : ", ") + n;
    throw Error(ErrorCode::missing_column, "no column '" + std::string(name) + "'; the columns are: " + existing);
  }
  return values.col(static_cast<Eigen::Index>(*at));
}

std::string joint_column(std::string_view quantity, std::string_view joint) {
  std::string name(quantity);
  name += '_';
  name += joint;
  return name;
}

std::string joint_column(std::string_view quantity, int number) { return joint_column(quantity, std::to_string(number)); }

std::vector<std::string> other_spellings(std::string_view name) {
  const std::optional<JointColumnParts> parts = joint_column_parts(name);
  if (!parts) return {};
  const std::string quantity(parts->quantity), number(parts->number);
  std::vector<std::string> spellings = {quantity + "_" + number, quantity + number};
  if (number == "1") spellings.push_back(quantity);
  std::erase(spellings, name);
  return spellings;
}

std::optional<std::size_t> find_column(const std::vector<std::string>& names, std::string_view name,
                                       std::vector<ColumnSpelling>* respelled) {
  const auto exact = std::find(names.begin(), names.end(), name);
  if (exact != names.end()) return static_cast<std::size_t>(exact - names.begin());
  const std::optional<JointColumnParts> parts = joint_column_parts(name);
  if (!parts) return std::nullopt;
  const std::string quantity(parts->quantity);
  // A bare name means joint 1 only where there is no joint 2; and joint 1 is a bare name only there.
  const bool single_joint = !contains(names, quantity + "_2") && !contains(names, quantity + "2");
  for (const std::string& spelling : other_spellings(name)) {
    if ((parts->bare || spelling == quantity) && !single_joint) continue;
    const auto found = std::find(names.begin(), names.end(), spelling);
    if (found == names.end()) continue;
    if (respelled) respelled->push_back({std::string(name), spelling});
    return static_cast<std::size_t>(found - names.begin());
  }
  return std::nullopt;
}

std::string spelling_note(const std::string& source, const std::vector<ColumnSpelling>& respelled) {
  if (respelled.empty()) return "";
  std::string note = "note: " + source + ": column ";
  for (std::size_t k = 0; k < respelled.size(); ++k) {
    note += (k == 0 ? "" : ", ") + respelled[k].requested + (k == 0 ? " read as " : " as ") + respelled[k].found;
  }
  note += " (the spellings q1 and, for one joint, q are deprecated: data sets name per-joint columns "
          "<quantity>_<joint>, e.g. q_1, residual_1; see docs/reference/conventions.md)";
  return note;
}

}  // namespace gpcomp::table
