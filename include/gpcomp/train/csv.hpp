// Kept so that consumers do not break: CSV reading moved to gpcomp::table (gpcomp/table/csv.hpp,
// library gpcomp::table, which gpcomp::train links). New code includes that header.
#pragma once

#include "gpcomp/table/csv.hpp"

namespace gpcomp::train {

using table::CsvColumns;
using table::CsvLayout;
using table::CsvNumber;
using table::csv_part;
using table::parse_csv_columns;
using table::parse_csv_header;
using table::parse_csv_lines;
using table::parse_csv_number;
using table::read_csv_columns;
using table::read_csv_header;
using table::read_csv_layout;
using table::read_file_range;

}  // namespace gpcomp::train
