// Reading numeric columns from a CSV file (robot logs, training data), and writing a Table as one.
//
// Reading.
// The format is plain comma-separated text: the first line that is neither blank nor a comment
// (`#` after optional spaces) is the header; blank and comment lines are skipped anywhere; \r\n
// line ends and a UTF-8 byte-order mark are accepted; spaces and tabs around fields are trimmed;
// header names may be wrapped in "...". There is no escaping: a field cannot hold a comma.
//
// Only the requested columns are parsed (as locale-independent decimal numbers, an optional
// leading '+' allowed); the others may hold any text, but every row must have as many fields as
// the header. Every failure throws gpcomp::Error with a message "path:line: ...", where line is
// the 1-based file line at fault, or 0 when the error concerns the file as a whole (it cannot be
// opened).
//
// A requested column that the header lacks is looked for under its other spellings
// (table.hpp's find_column: q_1 <-> q1 <-> a single joint's bare q); CsvColumns::respelled
// lists those, so that a tool can print spelling_note() once.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "gpcomp/table/table.hpp"

namespace gpcomp::table {

// Requested columns of a CSV file: a Table whose column_names are the requested names, in request
// order (column j of values holds column_names[j], whatever its spelling in the file). The caller
// owns everything; nothing refers back to the file.
struct CsvColumns : Table {
  std::string path;                       // the file that was read
  std::vector<std::size_t> line_numbers;  // 1-based file line of each row of values
  std::vector<ColumnSpelling> respelled;  // requested columns found under another spelling
};

// Names of all columns of the file's header, in file order (quotes removed).
std::vector<std::string> read_csv_header(const std::string& path);

// Parses the named columns of every data row. Requesting the same name twice is a usage error.
// Throws too_few_rows when the file has fewer than min_rows data rows (min_rows = 0 allows a
// header-only file, giving a 0 x names.size() matrix).
CsvColumns read_csv_columns(const std::string& path, const std::vector<std::string>& names,
                            std::size_t min_rows = 1);

// The same parse of text already in memory (the file functions read the file, then call these):
// `source` stands where the path would in messages and in CsvColumns::path. For callers that
// hold the bytes already, and for the fuzz targets (fuzz/).
std::vector<std::string> parse_csv_header(std::string_view text, const std::string& source);
CsvColumns parse_csv_columns(std::string_view text, const std::string& source,
                             const std::vector<std::string>& names, std::size_t min_rows = 1);

// One cell as a number, the rule every requested column follows. Spaces and tabs around it are
// trimmed; then it must be a whole decimal number as std::from_chars reads one (digits with an
// optional '.', an optional exponent e/E with a sign), an optional leading '+' or '-' allowed.
// A value too small for a double rounds to (signed) zero, as std::strtod does; one too large, an
// infinity or a NaN is non_finite. Anything else (empty, other text, hexadecimal floats, which
// strtod would take) is not_a_number. On ok, value holds the correctly rounded double, the same
// as strtod's (the project's differential fuzz target and tests compare the two on any bytes).
// Exponents of any length are handled: "47e9223372036854775807" is non_finite.
enum class CsvNumber { ok, not_a_number, non_finite };
CsvNumber parse_csv_number(std::string_view cell, double& value);

// Splitting one file between readers (gp-fit under mpirun): each reads the header's layout, its
// own byte range of whole data lines, and parses those lines numbered from the line they start
// on (counted from the '\n's before them), so messages name the file's line as a whole-file read
// does.
struct CsvLayout {
  std::vector<std::string> fields;  // the header's names, in file order
  std::size_t header_line = 0;      // 1-based
  std::size_t data_begin = 0;       // byte offset of the line after the header
  std::size_t file_size = 0;
};
// Reads the file only up to the end of its header line.
CsvLayout read_csv_layout(const std::string& path);
// Bytes [begin, end) of part `part` of `parts`: [data_begin, file_size) cut into equal byte runs,
// each cut moved forward past the next '\n', so every part holds whole lines and the parts
// tile the data. Reads only the bytes from each cut to the next line end.
std::pair<std::size_t, std::size_t> csv_part(const std::string& path, const CsvLayout& layout, int part, int parts);
// The file's bytes [begin, end).
std::string read_file_range(const std::string& path, std::size_t begin, std::size_t end);
// Data lines (no header) laid out as `layout` says; text's first line is file line first_line.
// Zero rows is allowed.
CsvColumns parse_csv_lines(std::string_view text, const std::string& source, const CsvLayout& layout,
                           const std::vector<std::string>& names, std::size_t first_line);

// Writing. CSV text: "# <comment>" (omitted when the comment is empty), the header, then one line
// per row. Numbers are written in the shortest form that reads back to the same double
// (std::to_chars), so a file is reproduced bit for bit. Throws gpcomp::Error (usage) when the
// table's names do not match its columns.
std::string format_csv(const Table& table, std::string_view comment);

// `value` in that shortest form (format_csv's cells; messages and command lines that must read
// back), appended to `out` or returned.
void append_number(std::string& out, double value);
std::string shortest_number(double value);

}  // namespace gpcomp::table
