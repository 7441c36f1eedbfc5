// Training data for a Gaussian process: N samples of d named inputs and m named outputs.
//
// A Dataset owns its matrices, stored as Eigen's default column-major MatrixXd; row i is sample
// i whatever the storage order of the data it was built from. Every way of building one checks
// the same invariants and throws gpcomp::Error otherwise: at least one input and one output
// column; equal row counts; finite values; one non-empty name per column and no name used twice,
// inputs and outputs together. Zero samples are allowed (load_dataset's min_rows guards files).
//
// Error codes: shapes and name counts that do not fit -> usage; an empty, duplicate or shared
// input/output name -> bad_header (usage in load_dataset, where the names are a request);
// NaN/Inf -> non_finite. CSV errors come from table::read_csv_columns.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/table/table.hpp"

namespace gpcomp::train {

struct Dataset {
  std::vector<std::string> input_names;   // one per column of inputs
  std::vector<std::string> output_names;  // one per column of outputs
  Eigen::MatrixXd inputs;                 // N x d, row i = sample i
  Eigen::MatrixXd outputs;                // N x m
  std::string source;                     // CSV path, or "" when built in memory
  // Requested columns found under another spelling (table::find_column): the caller may print
  // table::spelling_note(source, respelled) once.
  std::vector<table::ColumnSpelling> respelled;
  // Optional, one value per row, empty when the data have none: each sample's time [s] and run
  // label. fit_gp then reports the residual's autocorrelation time (train/time_series.hpp).
  Eigen::VectorXd time;
  Eigen::VectorXd run_labels;

  Eigen::Index rows() const { return inputs.rows(); }
  Eigen::Index input_dim() const { return inputs.cols(); }
  Eigen::Index output_dim() const { return outputs.cols(); }
};

// Reads the named input and output columns of a CSV file (see table/csv.hpp for the format and
// for the other spellings of a column that are found too), then dataset_from_table.
Dataset load_dataset(const std::string& csv_path, const std::vector<std::string>& inputs,
                     const std::vector<std::string>& outputs, std::size_t min_rows = 1);

// The same rows without their times and run labels.
Dataset without_time(Dataset data);

// The columns that hold each row's time and run label (empty: none).
struct TimeColumns {
  std::string time;
  std::string run;
};
// load_dataset, and the time and run columns into Dataset::time and run_labels (a column may be an
// input or an output too); a column the file lacks is missing_column, as for the others.
Dataset load_dataset(const std::string& csv_path, const std::vector<std::string>& inputs,
                     const std::vector<std::string>& outputs, const TimeColumns& time, std::size_t min_rows = 1);

// load_dataset's checks of the request before the file is read (usage errors: no inputs or
// outputs, an empty name, a name given twice or both an input and an output).
void check_dataset_request(const std::string& csv_path, const std::vector<std::string>& inputs,
                           const std::vector<std::string>& outputs);

// The training view of a table: the named inputs and outputs, each found as table::find_column
// finds it (under another spelling too; those are listed in Dataset::respelled), checked as
// load_dataset checks them (`source` names the table in messages, e.g. its file). A name that
// the table lacks throws missing_column with the table's columns.
Dataset dataset_from_table(const table::Table& table, const std::vector<std::string>& inputs,
                           const std::vector<std::string>& outputs, const std::string& source = "table");

// Copies the matrices (any storage order) into a Dataset. Empty name lists give x1..xd and
// y1..ym.
Dataset make_dataset(const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                     const Eigen::Ref<const Eigen::MatrixXd>& outputs,
                     std::vector<std::string> input_names = {},
                     std::vector<std::string> output_names = {});

// Collects samples one at a time, e.g. from a robot's control loop. Names are checked at
// construction, and each row when added (a row that throws is not added).
class DatasetBuilder {
 public:
  DatasetBuilder(std::vector<std::string> input_names, std::vector<std::string> output_names);

  void add_row(std::span<const double> input, std::span<const double> output);
  Eigen::Index rows() const { return rows_; }

  Dataset build() const;

 private:
  std::vector<std::string> input_names_;
  std::vector<std::string> output_names_;
  std::vector<double> input_values_;   // row-major, rows_ x input_names_.size()
  std::vector<double> output_values_;  // row-major, rows_ x output_names_.size()
  Eigen::Index rows_ = 0;
};

// "a, b,c" -> {"a", "b", "c"}, trimming spaces and tabs; an empty item throws a usage error.
std::vector<std::string> split_names(std::string_view comma_separated);

}  // namespace gpcomp::train
