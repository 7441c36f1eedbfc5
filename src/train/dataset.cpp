#include "gpcomp/train/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "gpcomp/table/csv.hpp"
#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {
namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

std::vector<std::string> default_names(const char* prefix, Eigen::Index count) {
  std::vector<std::string> names;
  for (Eigen::Index k = 1; k <= count; ++k) names.push_back(prefix + std::to_string(k));
  return names;
}

// Empty names, a name used twice within inputs or outputs, and a name that is both.
// `context` starts the message ("make_dataset", a CSV path, ...).
void check_names(const std::vector<std::string>& input_names,
                 const std::vector<std::string>& output_names, ErrorCode code,
                 const std::string& context) {
  auto check_list = [&](const std::vector<std::string>& names, const char* kind) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (names[k].empty()) {
        throw Error(code, context + ": " + kind + " name " + std::to_string(k + 1) + " is empty");
      }
      if (std::find(names.begin(), names.begin() + k, names[k]) != names.begin() + k) {
        throw Error(code, context + ": " + kind + " name '" + names[k] + "' is given twice");
      }
    }
  };
  check_list(input_names, "input");
  check_list(output_names, "output");
  for (const auto& name : input_names) {
    if (std::find(output_names.begin(), output_names.end(), name) != output_names.end()) {
      throw Error(code, context + ": '" + name + "' is both an input and an output");
    }
  }
}

void check_finite(const Eigen::Ref<const Eigen::MatrixXd>& values,
                  const std::vector<std::string>& names, const char* kind,
                  const std::string& context, Eigen::Index first_sample = 0) {
  if (values.allFinite()) return;
  // Report the first offender in sample order, the order a user reads the data in.
  for (Eigen::Index i = 0; i < values.rows(); ++i) {
    for (Eigen::Index j = 0; j < values.cols(); ++j) {
      if (!std::isfinite(values(i, j))) {
        throw Error(ErrorCode::non_finite,
                    context + ": " + kind + " '" + names[static_cast<std::size_t>(j)] +
                        "' of sample " + std::to_string(first_sample + i) + " (0-based) is not finite (" +
                        std::to_string(values(i, j)) + ")");
      }
    }
  }
}

}  // namespace

void check_dataset_request(const std::string& csv_path, const std::vector<std::string>& inputs,
                           const std::vector<std::string>& outputs) {
  const std::string context = csv_path + ":0";  // the file's error format; line 0: no line at fault
  if (inputs.empty()) throw Error(ErrorCode::usage, context + ": no input columns given");
  if (outputs.empty()) throw Error(ErrorCode::usage, context + ": no output columns given");
  check_names(inputs, outputs, ErrorCode::usage, context);
}

Dataset load_dataset(const std::string& csv_path, const std::vector<std::string>& inputs,
                     const std::vector<std::string>& outputs, std::size_t min_rows) {
  return load_dataset(csv_path, inputs, outputs, TimeColumns{}, min_rows);
}

Dataset load_dataset(const std::string& csv_path, const std::vector<std::string>& inputs,
                     const std::vector<std::string>& outputs, const TimeColumns& time, std::size_t min_rows) {
  check_dataset_request(csv_path, inputs, outputs);

  std::vector<std::string> columns = inputs;
  columns.insert(columns.end(), outputs.begin(), outputs.end());
  for (const std::string* extra : {&time.time, &time.run}) {
    if (!extra->empty() && std::find(columns.begin(), columns.end(), *extra) == columns.end()) columns.push_back(*extra);
  }
  // Only the requested columns are parsed; the reader has matched their spellings already, so
  // the table's names are the requested ones.
  table::CsvColumns csv = table::read_csv_columns(csv_path, columns, min_rows);
  Dataset dataset = dataset_from_table(csv, inputs, outputs, csv_path);
  dataset.respelled = std::move(csv.respelled);
  // The reader refuses a value that is not finite, so the times are.
  if (!time.time.empty()) dataset.time = csv.column(time.time);
  if (!time.run.empty()) dataset.run_labels = csv.column(time.run);
  return dataset;
}

Dataset dataset_from_table(const table::Table& table, const std::vector<std::string>& inputs,
                           const std::vector<std::string>& outputs, const std::string& source) {
  check_dataset_request(source, inputs, outputs);
  if (static_cast<Eigen::Index>(table.column_names.size()) != table.values.cols()) {
    throw Error(ErrorCode::usage, source + ": " + std::to_string(table.column_names.size()) + " column names for " +
                                      std::to_string(table.values.cols()) + " columns");
  }
  std::vector<table::ColumnSpelling> respelled;
  auto select = [&](const std::vector<std::string>& names, const char* kind) {
    Eigen::MatrixXd selected(table.values.rows(), static_cast<Eigen::Index>(names.size()));
    std::string missing;
    for (std::size_t j = 0; j < names.size(); ++j) {
      const std::optional<std::size_t> at = table::find_column(table.column_names, names[j], &respelled);
      if (!at) {
        missing += (missing.empty() ? "'" : ", '") + names[j] + "'";
        continue;
      }
      selected.col(static_cast<Eigen::Index>(j)) = table.values.col(static_cast<Eigen::Index>(*at));
    }
    if (!missing.empty()) {
      std::string existing;
      for (const auto& name : table.column_names) existing += (existing.empty() ? "" : ", ") + name;
      throw Error(ErrorCode::missing_column, source + ": no " + kind + " column " + missing + "; the columns are: " + existing);
    }
    return selected;
  };
  Dataset dataset;
  dataset.inputs = select(inputs, "input");
  dataset.outputs = select(outputs, "output");
  check_finite(dataset.inputs, inputs, "input", source);
  check_finite(dataset.outputs, outputs, "output", source);
  dataset.input_names = inputs;
  dataset.output_names = outputs;
  dataset.source = source;
  dataset.respelled = std::move(respelled);
  return dataset;
}

Dataset make_dataset(const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                     const Eigen::Ref<const Eigen::MatrixXd>& outputs,
                     std::vector<std::string> input_names,
                     std::vector<std::string> output_names) {
  const std::string context = "make_dataset";
  if (inputs.cols() == 0) throw Error(ErrorCode::usage, context + ": no input columns");
  if (outputs.cols() == 0) throw Error(ErrorCode::usage, context + ": no output columns");
  if (inputs.rows() != outputs.rows()) {
    throw Error(ErrorCode::usage, context + ": inputs have " + std::to_string(inputs.rows()) +
                                      " rows but outputs have " + std::to_string(outputs.rows()));
  }
  if (input_names.empty()) input_names = default_names("x", inputs.cols());
  if (output_names.empty()) output_names = default_names("y", outputs.cols());
  auto check_count = [&](const std::vector<std::string>& names, Eigen::Index cols, const char* kind) {
    if (static_cast<Eigen::Index>(names.size()) != cols) {
      throw Error(ErrorCode::usage, context + ": " + std::to_string(names.size()) + " " + kind +
                                        " names for " + std::to_string(cols) + " " + kind + " columns");
    }
  };
  check_count(input_names, inputs.cols(), "input");
  check_count(output_names, outputs.cols(), "output");
  check_names(input_names, output_names, ErrorCode::bad_header, context);
  check_finite(inputs, input_names, "input", context);
  check_finite(outputs, output_names, "output", context);

  Dataset dataset;
  dataset.input_names = std::move(input_names);
  dataset.output_names = std::move(output_names);
  dataset.inputs = inputs;
  dataset.outputs = outputs;
  return dataset;
}

DatasetBuilder::DatasetBuilder(std::vector<std::string> input_names,
                               std::vector<std::string> output_names)
    : input_names_(std::move(input_names)), output_names_(std::move(output_names)) {
  const std::string context = "DatasetBuilder";
  if (input_names_.empty()) throw Error(ErrorCode::usage, context + ": no input names");
  if (output_names_.empty()) throw Error(ErrorCode::usage, context + ": no output names");
  check_names(input_names_, output_names_, ErrorCode::bad_header, context);
}

void DatasetBuilder::add_row(std::span<const double> input, std::span<const double> output) {
  const std::string context = "DatasetBuilder::add_row";
  if (input.size() != input_names_.size() || output.size() != output_names_.size()) {
    throw Error(ErrorCode::usage,
                context + ": expected " + std::to_string(input_names_.size()) + " inputs and " +
                    std::to_string(output_names_.size()) + " outputs, got " +
                    std::to_string(input.size()) + " and " + std::to_string(output.size()));
  }
  // Checked here rather than in build(), so that the message points at the row being added.
  using ConstRowMap = Eigen::Map<const Eigen::Matrix<double, 1, Eigen::Dynamic>>;
  check_finite(ConstRowMap(input.data(), static_cast<Eigen::Index>(input.size())), input_names_,
               "input", context, rows_);
  check_finite(ConstRowMap(output.data(), static_cast<Eigen::Index>(output.size())), output_names_,
               "output", context, rows_);
  input_values_.insert(input_values_.end(), input.begin(), input.end());
  output_values_.insert(output_values_.end(), output.begin(), output.end());
  ++rows_;
}

Dataset DatasetBuilder::build() const {
  const Eigen::Map<const RowMajorMatrix> inputs(input_values_.data(), rows_,
                                                static_cast<Eigen::Index>(input_names_.size()));
  const Eigen::Map<const RowMajorMatrix> outputs(output_values_.data(), rows_,
                                                 static_cast<Eigen::Index>(output_names_.size()));
  return make_dataset(inputs, outputs, input_names_, output_names_);
}

std::vector<std::string> split_names(std::string_view comma_separated) {
  auto is_blank = [](char c) { return c == ' ' || c == '\t'; };
  std::vector<std::string> names;
  for (std::size_t start = 0;;) {
    const std::size_t comma = std::min(comma_separated.find(',', start), comma_separated.size());
    std::string_view name = comma_separated.substr(start, comma - start);
    while (!name.empty() && is_blank(name.front())) name.remove_prefix(1);
    while (!name.empty() && is_blank(name.back())) name.remove_suffix(1);
    if (name.empty()) {
      throw Error(ErrorCode::usage, "empty name at position " + std::to_string(names.size() + 1) +
                                        " in the list \"" + std::string(comma_separated) + "\"");
    }
    names.emplace_back(name);
    if (comma == comma_separated.size()) return names;
    start = comma + 1;
  }
}

Dataset without_time(Dataset data) {
  data.time.resize(0);
  data.run_labels.resize(0);
  return data;
}

}  // namespace gpcomp::train
