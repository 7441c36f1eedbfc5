#include "gpcomp/table/csv.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string_view>
#include <system_error>
#include <unordered_map>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::table {
namespace {

// Longest cell text quoted in an error message; a runaway cell would drown the message.
constexpr std::size_t kMaxQuotedChars = 40;

[[noreturn]] void fail(ErrorCode code, const std::string& path, std::size_t line,
                       const std::string& what) {
  throw Error(code, path + ":" + std::to_string(line) + ": " + what);
}

bool is_blank(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view text) {
  while (!text.empty() && is_blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_blank(text.back())) text.remove_suffix(1);
  return text;
}

std::string quoted(std::string_view text) {
  std::string result = "\"";
  result.append(text.substr(0, kMaxQuotedChars));
  result.append(text.size() > kMaxQuotedChars ? "...\"" : "\"");
  return result;
}

std::string plural(std::size_t count, const char* noun) {
  return std::to_string(count) + " " + noun + (count == 1 ? "" : "s");
}

// Blank lines and comment lines carry no data anywhere in the file.
bool is_skipped(std::string_view line) {
  line = trim(line);
  return line.empty() || line.front() == '#';
}

// Splits text into lines without their "\n" or "\r\n" terminator, counting 1-based line numbers.
class LineReader {
 public:
  // first_line: the 1-based file line number of text's first line.
  explicit LineReader(std::string_view text, std::size_t first_line = 1)
      : next_(text.data()), end_(text.data() + text.size()), line_number_(first_line - 1) {}

  bool next(std::string_view& line) {
    if (next_ == end_) return false;
    const char* newline = static_cast<const char*>(std::memchr(next_, '\n', end_ - next_));
    const char* line_end = newline ? newline : end_;
    terminated_ = newline != nullptr;
    line = std::string_view(next_, line_end - next_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    next_ = newline ? newline + 1 : end_;
    ++line_number_;
    return true;
  }

  std::size_t line_number() const { return line_number_; }  // of the line last returned
  bool terminated() const { return terminated_; }             // ... and whether a '\n' ended it
  const char* rest() const { return next_; }                  // first byte not yet returned
  const char* end() const { return end_; }

 private:
  const char* next_;
  const char* end_;
  std::size_t line_number_;
  bool terminated_ = false;
};

// The file's bytes. Not a std::string: resize() would zero-fill a buffer that is about to be
// overwritten, a measurable cost on large logs.
struct FileBytes {
  std::unique_ptr<char[]> data;
  std::size_t size = 0;

  std::string_view text() const { return std::string_view(data.get(), size); }
};

std::string_view without_byte_order_mark(std::string_view text) {
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // UTF-8 byte-order mark
  return text;
}

// Whether the bytes read so far hold the whole header line (more bytes may follow).
bool holds_complete_header(std::string_view text) {
  LineReader lines(without_byte_order_mark(text));
  std::string_view line;
  while (lines.next(line)) {
    if (!lines.terminated()) return false;  // the line may go on in the next block
    if (!is_skipped(line)) return true;
  }
  return false;
}

// Reads the file: a regular file with a single read of its whole size; with header_only, just
// enough 64 KiB blocks to hold the header line. Unknown sizes (pipes) grow the buffer.
FileBytes read_file(const std::string& path, bool header_only) {
  // Asked first: fopen() accepts a directory, and its reported size is meaningless.
  std::error_code status_error;
  const auto status = std::filesystem::status(path, status_error);
  if (std::filesystem::is_directory(status)) {
    fail(ErrorCode::file_not_found, path, 0, "cannot read file: it is a directory");
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) {
    fail(ErrorCode::file_not_found, path, 0,
         "cannot open file: " + std::generic_category().message(errno));
  }
  constexpr std::size_t kBlock = 1 << 16;
  std::size_t capacity = kBlock;
  if (!header_only && std::filesystem::is_regular_file(status)) {
    std::error_code size_error;
    const std::uintmax_t size = std::filesystem::file_size(path, size_error);
    // One byte of slack, so that the read comes up short and EOF is seen without a second call.
    if (!size_error) capacity = static_cast<std::size_t>(size) + 1;
  }
  FileBytes bytes;
  bytes.data = std::make_unique_for_overwrite<char[]>(capacity);
  for (;;) {
    const std::size_t wanted = header_only ? std::min(kBlock, capacity - bytes.size) : capacity - bytes.size;
    const std::size_t got = std::fread(bytes.data.get() + bytes.size, 1, wanted, file.get());
    bytes.size += got;
    const bool at_end = got < wanted;
    if (at_end) break;
    if (header_only && holds_complete_header(bytes.text())) break;
    if (bytes.size == capacity) {
      capacity *= 2;
      auto larger = std::make_unique_for_overwrite<char[]>(capacity);
      std::memcpy(larger.get(), bytes.data.get(), bytes.size);
      bytes.data = std::move(larger);
    }
  }
  if (std::ferror(file.get())) {
    fail(ErrorCode::file_not_found, path, 0,
         "cannot read file: " + std::generic_category().message(errno));
  }
  return bytes;
}

std::vector<std::string> parse_header(std::string_view line, const std::string& path,
                                      std::size_t line_number) {
  std::vector<std::string> names;
  std::string problems;
  auto add_problem = [&problems](const std::string& problem) {
    problems += (problems.empty() ? "" : "; ") + problem;
  };
  for (std::size_t start = 0;;) {
    const std::size_t comma = std::min(line.find(',', start), line.size());
    std::string_view name = trim(line.substr(start, comma - start));
    const bool opens = name.starts_with('"');
    const bool closes = name.size() >= 2 && name.ends_with('"');
    if (opens && closes) {
      name = trim(name.substr(1, name.size() - 2));
    } else if (opens || name.ends_with('"')) {
      add_problem("unbalanced quote in field " + std::to_string(names.size() + 1) + " " +
                  quoted(name));
    }
    if (name.empty()) add_problem("field " + std::to_string(names.size() + 1) + " has an empty name");
    names.emplace_back(name);
    if (comma == line.size()) break;
    start = comma + 1;
  }
  // Name every duplicate with all its fields, so that one run shows everything to fix.
  std::unordered_map<std::string_view, std::vector<std::size_t>> fields_of_name;
  for (std::size_t field = 0; field < names.size(); ++field) {
    if (!names[field].empty()) fields_of_name[names[field]].push_back(field + 1);
  }
  for (std::size_t field = 0; field < names.size(); ++field) {
    const auto& fields = fields_of_name[names[field]];
    if (fields.size() < 2 || fields.front() != field + 1) continue;  // report each name once
    std::string list;
    for (std::size_t f : fields) list += (list.empty() ? "" : ", ") + std::to_string(f);
    add_problem("duplicate column name '" + names[field] + "' (fields " + list + ")");
  }
  if (!problems.empty()) fail(ErrorCode::bad_header, path, line_number, "bad header: " + problems);
  return names;
}

struct Header {
  std::vector<std::string> names;
  std::size_t line_number = 0;
};

// Finds and parses the header; leaves `lines` just after it.
Header read_header(LineReader& lines, const std::string& path) {
  std::string_view line;
  while (lines.next(line)) {
    if (!is_skipped(line)) return {parse_header(line, path, lines.line_number()), lines.line_number()};
  }
  fail(ErrorCode::empty_file, path, lines.line_number(),
       "no header line (the file is empty or holds only comments and blank lines)");
}

// from_chars reports result_out_of_range both for 1e400 and for 1e-400. Tells them apart by the
// sign of the decimal exponent of the leading significant digit. `number` is known to be
// well-formed and to hold a non-zero digit. The written exponent saturates at kExponentCap, far
// beyond any double's range (10^308) and small enough that 10 kExponentCap + 9 fits a long long;
// the digits' part is at most the cell's length (less than 2^59 bytes on any machine), so their
// sum cannot overflow whatever digits a cell holds.
constexpr long long kExponentCap = 1LL << 59;

bool overflows(std::string_view number) {
  std::size_t i = (number.starts_with('-') || number.starts_with('+')) ? 1 : 0;
  auto is_digit = [&](std::size_t k) { return k < number.size() && number[k] >= '0' && number[k] <= '9'; };
  while (is_digit(i) && number[i] == '0') ++i;
  long long leading_exponent = -1;
  while (is_digit(i)) ++leading_exponent, ++i;
  if (i < number.size() && number[i] == '.') {
    ++i;
    if (leading_exponent < 0) {
      while (is_digit(i) && number[i] == '0') --leading_exponent, ++i;
    }
    while (is_digit(i)) ++i;
  }
  long long exponent = 0;
  if (i < number.size() && (number[i] == 'e' || number[i] == 'E')) {
    ++i;
    const bool negative = i < number.size() && number[i] == '-';
    if (i < number.size() && (number[i] == '+' || number[i] == '-')) ++i;
    for (; is_digit(i); ++i) exponent = std::min(exponent * 10 + (number[i] - '0'), kExponentCap);
    if (negative) exponent = -exponent;
  }
  return leading_exponent + exponent > 0;
}

}  // namespace

CsvNumber parse_csv_number(std::string_view cell, double& value) {
  cell = trim(cell);
  const char* first = cell.data();
  const char* last = first + cell.size();
  // from_chars takes no '+', but "+2.5" is a fine number; "+-2" is not.
  if (first != last && *first == '+') {
    ++first;
    if (first == last || *first == '+' || *first == '-') return CsvNumber::not_a_number;
  }
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ptr != last || first == last) return CsvNumber::not_a_number;
  if (ec == std::errc::result_out_of_range) {
    if (overflows(cell)) return CsvNumber::non_finite;
    value = cell.starts_with('-') ? -0.0 : 0.0;  // underflow rounds to zero, as strtod does
    return CsvNumber::ok;
  }
  if (ec != std::errc()) return CsvNumber::not_a_number;
  return std::isfinite(value) ? CsvNumber::ok : CsvNumber::non_finite;
}

namespace {

std::size_t count_fields(std::string_view line) {
  return static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
}

[[noreturn]] void fail_ragged(const std::string& path, std::size_t line_number, std::size_t found,
                              const Header& header) {
  fail(ErrorCode::ragged_row, path, line_number,
       "expected " + plural(header.names.size(), "field") + " as in the header (line " +
           std::to_string(header.line_number) + "), found " + std::to_string(found));
}

void check_requested_names(const std::vector<std::string>& names, const std::string& path) {
  for (std::size_t j = 0; j < names.size(); ++j) {
    if (std::find(names.begin(), names.begin() + j, names[j]) != names.begin() + j) {
      fail(ErrorCode::usage, path, 0, "column '" + names[j] + "' is requested twice");
    }
  }
}

// The data lines after the header (lines just past it), as CsvColumns.
CsvColumns parse_rows(LineReader& lines, const Header& header, const std::string& source,
                      const std::vector<std::string>& names, std::size_t min_rows) {
  // slot_of_field[f]: column of `values` that field f fills, or -1 for a field not requested.
  std::vector<int> slot_of_field(header.names.size(), -1);
  std::vector<ColumnSpelling> respelled;
  std::string missing;
  for (std::size_t j = 0; j < names.size(); ++j) {
    const std::optional<std::size_t> found = find_column(header.names, names[j], &respelled);
    if (found && slot_of_field[*found] >= 0) {  // two spellings of one column were requested
      fail(ErrorCode::usage, source, 0, "column '" + names[j] + "' is requested twice (also as '" +
                                            names[static_cast<std::size_t>(slot_of_field[*found])] + "')");
    }
    if (!found) {
      missing += (missing.empty() ? "'" : ", '") + names[j] + "'";
    } else {
      slot_of_field[*found] = static_cast<int>(j);
    }
  }
  if (!missing.empty()) {
    std::string existing;
    for (const auto& name : header.names) existing += (existing.empty() ? "" : ", ") + name;
    fail(ErrorCode::missing_column, source, header.line_number,
         "no column " + missing + " in the header; the columns are: " + existing);
  }

  // Each remaining line holds at most one row; exact unless comments or blank lines follow.
  const std::size_t max_rows =
      static_cast<std::size_t>(std::count(lines.rest(), lines.end(), '\n')) +
      (lines.rest() != lines.end() && lines.end()[-1] != '\n' ? 1 : 0);
  const Eigen::Index column_count = static_cast<Eigen::Index>(names.size());
  Eigen::MatrixXd values(static_cast<Eigen::Index>(max_rows), column_count);
  std::vector<std::size_t> line_numbers(max_rows);

  double* const storage = values.data();
  const std::size_t field_count = header.names.size();
  std::size_t row = 0;
  std::string_view line;
  while (lines.next(line)) {
    if (is_skipped(line)) continue;
    const char* cursor = line.data();
    const char* const line_end = cursor + line.size();
    for (std::size_t field = 0;; ++field) {
      const char* comma = static_cast<const char*>(std::memchr(cursor, ',', line_end - cursor));
      const char* field_end = comma ? comma : line_end;
      if (field + 1 == field_count && comma) fail_ragged(source, lines.line_number(), count_fields(line), header);
      if (!comma && field + 1 != field_count) fail_ragged(source, lines.line_number(), field + 1, header);
      const int slot = slot_of_field[field];
      if (slot >= 0) {
        double& value = storage[static_cast<std::size_t>(slot) * max_rows + row];
        const std::string_view cell(cursor, field_end - cursor);
        const CsvNumber status = parse_csv_number(cell, value);
        if (status != CsvNumber::ok) {
          // A missing or extra field shifts the columns: report that rather than its symptom.
          const std::size_t found_fields = count_fields(line);
          if (found_fields != field_count) fail_ragged(source, lines.line_number(), found_fields, header);
          const std::string where = "column '" + header.names[field] + "' (field " +
                                    std::to_string(field + 1) + "): ";
          if (status == CsvNumber::non_finite) {
            fail(ErrorCode::non_finite, source, lines.line_number(),
                 where + "value is not finite (or out of the range of a double): " + quoted(trim(cell)));
          }
          fail(ErrorCode::not_a_number, source, lines.line_number(),
               where + "expected a number, found " + quoted(trim(cell)));
        }
      }
      if (!comma) break;
      cursor = comma + 1;
    }
    line_numbers[row] = lines.line_number();
    ++row;
  }

  if (row < min_rows) {
    std::string what = "needs at least " + plural(min_rows, "row") + ", found " + std::to_string(row);
    if (row == 0) what += " (no data rows after the header on line " + std::to_string(header.line_number) + ")";
    fail(ErrorCode::too_few_rows, source, lines.line_number(), what);
  }

  CsvColumns columns;
  columns.path = source;
  columns.column_names = names;
  columns.respelled = std::move(respelled);
  if (row == max_rows) {
    columns.values = std::move(values);
  } else {
    columns.values = values.topRows(static_cast<Eigen::Index>(row));
  }
  line_numbers.resize(row);
  columns.line_numbers = std::move(line_numbers);
  return columns;
}

}  // namespace

std::vector<std::string> parse_csv_header(std::string_view text, const std::string& source) {
  LineReader lines(without_byte_order_mark(text));
  return read_header(lines, source).names;
}

std::vector<std::string> read_csv_header(const std::string& path) {
  const FileBytes bytes = read_file(path, /*header_only=*/true);
  return parse_csv_header(bytes.text(), path);
}

CsvColumns read_csv_columns(const std::string& path, const std::vector<std::string>& names,
                            std::size_t min_rows) {
  check_requested_names(names, path);  // before the file is read: a usage error costs nothing
  const FileBytes bytes = read_file(path, /*header_only=*/false);
  return parse_csv_columns(bytes.text(), path, names, min_rows);
}

CsvColumns parse_csv_columns(std::string_view text, const std::string& source,
                             const std::vector<std::string>& names, std::size_t min_rows) {
  check_requested_names(names, source);
  LineReader lines(without_byte_order_mark(text));
  const Header header = read_header(lines, source);
  return parse_rows(lines, header, source, names, min_rows);
}

CsvLayout read_csv_layout(const std::string& path) {
  const FileBytes bytes = read_file(path, /*header_only=*/true);
  const std::string_view text = without_byte_order_mark(bytes.text());
  LineReader lines(text);
  Header header = read_header(lines, path);
  CsvLayout layout;
  layout.fields = std::move(header.names);
  layout.header_line = header.line_number;
  layout.data_begin = static_cast<std::size_t>(lines.rest() - bytes.data.get());
  std::error_code size_error;
  const std::uintmax_t size = std::filesystem::file_size(path, size_error);
  if (size_error) fail(ErrorCode::file_not_found, path, 0, "cannot tell the file's size: " + size_error.message());
  layout.file_size = static_cast<std::size_t>(size);
  return layout;
}

std::pair<std::size_t, std::size_t> csv_part(const std::string& path, const CsvLayout& layout, int part, int parts) {
  if (parts < 1 || part < 0 || part >= parts) {
    throw Error(ErrorCode::usage, "csv_part: part " + std::to_string(part) + " of " + std::to_string(parts));
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) fail(ErrorCode::file_not_found, path, 0, "cannot open file: " + std::generic_category().message(errno));
  const std::size_t begin = layout.data_begin, size = std::max(layout.file_size, layout.data_begin);
  // Cut k of parts, moved forward to the start of the next line (just past a '\n').
  const auto cut = [&](int k) -> std::size_t {
    if (k == 0) return begin;
    if (k == parts) return size;
    // (size - begin) / parts * k + remainder share: no overflow for any file size.
    const std::size_t span = size - begin, whole = span / static_cast<std::size_t>(parts), rest = span % static_cast<std::size_t>(parts);
    std::size_t at = begin + whole * static_cast<std::size_t>(k) + rest * static_cast<std::size_t>(k) / static_cast<std::size_t>(parts);
    if (at <= begin) return begin;
    if (std::fseek(file.get(), static_cast<long>(at - 1), SEEK_SET) != 0) {
      fail(ErrorCode::file_not_found, path, 0, "cannot seek in file: " + std::generic_category().message(errno));
    }
    --at;
    char block[4096];
    for (;;) {
      const std::size_t got = std::fread(block, 1, sizeof block, file.get());
      if (got == 0) return size;
      if (const void* nl = std::memchr(block, '\n', got)) return at + static_cast<std::size_t>(static_cast<const char*>(nl) - block) + 1;
      at += got;
    }
  };
  return {cut(part), cut(part + 1)};
}

std::string read_file_range(const std::string& path, std::size_t begin, std::size_t end) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) fail(ErrorCode::file_not_found, path, 0, "cannot open file: " + std::generic_category().message(errno));
  std::string bytes(end > begin ? end - begin : 0, '\0');
  if (!bytes.empty() && (std::fseek(file.get(), static_cast<long>(begin), SEEK_SET) != 0 ||
                         std::fread(bytes.data(), 1, bytes.size(), file.get()) != bytes.size())) {
    fail(ErrorCode::file_not_found, path, 0, "cannot read bytes " + std::to_string(begin) + " to " + std::to_string(end) +
                                                 " of the file: " + std::generic_category().message(errno));
  }
  return bytes;
}

CsvColumns parse_csv_lines(std::string_view text, const std::string& source, const CsvLayout& layout,
                           const std::vector<std::string>& names, std::size_t first_line) {
  check_requested_names(names, source);
  LineReader lines(text, first_line);
  return parse_rows(lines, Header{layout.fields, layout.header_line}, source, names, 0);
}

void append_number(std::string& out, double value) {
  // 32 characters hold any double's shortest form ("-2.2250738585072014e-308" is 24).
  char buffer[32];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  if (error != std::errc()) throw Error(ErrorCode::io, "cannot format a number");
  out.append(buffer, end);
}

std::string shortest_number(double value) {
  std::string text;
  append_number(text, value);
  return text;
}

std::string format_csv(const Table& table, std::string_view comment) {
  if (static_cast<Eigen::Index>(table.column_names.size()) != table.values.cols()) {
    throw Error(ErrorCode::usage, "format_csv: " + std::to_string(table.column_names.size()) + " column names for " +
                                      std::to_string(table.values.cols()) + " columns");
  }
  std::string out;
  // About 20 characters a number.
  out.reserve(static_cast<std::size_t>(table.values.size()) * 21 + 256);
  if (!comment.empty()) {
    out += "# ";
    out += comment;
    out += '\n';
  }
  for (std::size_t j = 0; j < table.column_names.size(); ++j) {
    if (j > 0) out += ',';
    out += table.column_names[j];
  }
  out += '\n';
  for (Eigen::Index i = 0; i < table.values.rows(); ++i) {
    for (Eigen::Index j = 0; j < table.values.cols(); ++j) {
      if (j > 0) out += ',';
      append_number(out, table.values(i, j));
    }
    out += '\n';
  }
  return out;
}

}  // namespace gpcomp::table
