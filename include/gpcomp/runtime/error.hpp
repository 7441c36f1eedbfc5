// Errors shared by the runtime and the training side.
//
// Everything that reads user input (CSV files, kernel specs, model files, command lines) reports
// failure by throwing gpcomp::Error. Its code() is also the exit status of the command-line tools,
// so a script can tell the failures apart. The real-time prediction path never throws: it returns
// a gpcomp::runtime::PredictStatus instead (see predictor.hpp).
#pragma once

#include <stdexcept>
#include <string>

// In gpcomp::, not gpcomp::runtime::, because every gpcomp library uses it.
namespace gpcomp {

enum class ErrorCode : int {
  usage = 2,            // bad command line
  file_not_found = 3,   // missing or unreadable file
  empty_file = 4,       // file without a header or without data
  bad_header = 5,       // duplicate or empty column names
  missing_column = 6,   // a requested column does not exist
  ragged_row = 7,       // a row with the wrong number of fields
  not_a_number = 8,     // a cell that does not parse as a number
  non_finite = 9,       // NaN or Inf in the data
  too_few_rows = 10,    // fewer rows than the method needs
  bad_kernel_spec = 11, // kernel spec string does not parse
  bad_parameter = 12,   // hyperparameter name, value or bound out of place
  numerical = 13,       // factorisation failed even with the largest jitter
  bad_model = 14,       // model file corrupt, wrong version or inconsistent
  io = 15,              // could not write an output file
  bad_time = 16,        // a log's time stamps repeat, go backwards or leave a gap
  bad_log = 17,         // a robot log (ROS 2 bag) truncated, corrupt or of an unknown format
  unexplained = 18,     // a log whose torques the nominal model does not explain (gp-residual --strict)
};

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const noexcept { return code_; }
  int exit_code() const noexcept { return static_cast<int>(code_); }

 private:
  ErrorCode code_;
};

// Short, stable name of an error code ("missing_column", ...), for JSON output.
const char* error_code_name(ErrorCode code) noexcept;

}  // namespace gpcomp
