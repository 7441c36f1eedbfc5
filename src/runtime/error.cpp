#include "gpcomp/runtime/error.hpp"

namespace gpcomp {

const char* error_code_name(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::usage: return "usage";
    case ErrorCode::file_not_found: return "file_not_found";
    case ErrorCode::empty_file: return "empty_file";
    case ErrorCode::bad_header: return "bad_header";
    case ErrorCode::missing_column: return "missing_column";
    case ErrorCode::ragged_row: return "ragged_row";
    case ErrorCode::not_a_number: return "not_a_number";
    case ErrorCode::non_finite: return "non_finite";
    case ErrorCode::too_few_rows: return "too_few_rows";
    case ErrorCode::bad_kernel_spec: return "bad_kernel_spec";
    case ErrorCode::bad_parameter: return "bad_parameter";
    case ErrorCode::numerical: return "numerical";
    case ErrorCode::bad_model: return "bad_model";
    case ErrorCode::io: return "io";
    case ErrorCode::bad_time: return "bad_time";
    case ErrorCode::bad_log: return "bad_log";
    case ErrorCode::unexplained: return "unexplained";
  }
  return "unknown";
}

}  // namespace gpcomp
