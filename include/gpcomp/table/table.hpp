// The one table type of the toolkit: named numeric columns, one row per sample. The data sets
// that gp-sim and gp-residual write, the columns read from a CSV file (csv.hpp), and the tables
// that train turns into its inputs/outputs view (train::Dataset) are all Tables.
//
// Column names follow one convention (docs/reference/conventions.md, "Column names of data sets"): a per-joint
// column is <quantity>_<joint>, where <joint> is the joint's URDF name when the data come from a
// robot with named joints (gp-residual), else its 1-based number from base to tip (gp-sim):
// q_1, dq_1, ddq_1, residual_1, tau_1, ... Other columns have plain names (t, trajectory).
//
// The earlier spellings, <quantity><k> (q1, residual2) and the single-joint pendulum's bare
// <quantity> (q, residual), are still found by find_column, for now (deprecated).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace gpcomp::table {

struct Table {
  std::vector<std::string> column_names;  // one per column of values, no name twice
  Eigen::MatrixXd values;                 // rows x column_names.size()

  Eigen::Index rows() const { return values.rows(); }
  Eigen::Index cols() const { return values.cols(); }
  // The column called exactly `name`, if any (no other spelling: see find_column for that).
  std::optional<std::size_t> index_of(std::string_view name) const;
  // Column `name` (found as find_column finds it). Throws gpcomp::Error (missing_column) naming
  // the column and the table's columns.
  Eigen::Ref<const Eigen::VectorXd> column(std::string_view name) const;
};

// The convention's name of joint `joint`'s (URDF name) or joint number `number`'s (1-based)
// column of `quantity`: joint_column("q", "elbow") = "q_elbow", joint_column("residual", 2) =
// "residual_2".
std::string joint_column(std::string_view quantity, std::string_view joint);
std::string joint_column(std::string_view quantity, int number);

// The other spellings of a numbered joint column, new and old, that a reader tries when `name`
// itself is absent, in this order: for "q_1", "q1" or a bare "q": "q_1", "q1", "q" (the bare
// name only for joint 1), leaving out `name` itself. Empty for a name that is none of these forms
// (a name ending in a digit not preceded by a letter or '_' letter, e.g. "x_01").
std::vector<std::string> other_spellings(std::string_view name);

// A requested column found under another spelling.
struct ColumnSpelling {
  std::string requested;  // the name asked for
  std::string found;      // the name in the file
};

// The one alias rule: the position of `name` in `names`, else of its first other spelling
// (other_spellings) there. A bare name ("q") stands for joint 1's column only when there is no
// joint 2 ("q_2" or "q2"): then it is the single-joint pendulum's. When the column is found under
// another spelling and `respelled` is not null, {name, found} is appended to it.
std::optional<std::size_t> find_column(const std::vector<std::string>& names, std::string_view name,
                                       std::vector<ColumnSpelling>* respelled = nullptr);

// One line that tells a user the spellings they used or read are deprecated, e.g.
// "note: data.csv: column q1 read as q_1, residual1 as residual_1 (q1, q and the like are the
// deprecated spellings of q_1: the tools write <quantity>_<joint>, docs/reference/conventions.md)"; empty when
// `respelled` is.
std::string spelling_note(const std::string& source, const std::vector<ColumnSpelling>& respelled);

}  // namespace gpcomp::table
