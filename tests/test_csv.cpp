// Tests of read_csv_header / read_csv_columns: the accepted format, exact values, and every
// error case with its code and the parts of the message a user needs (line, column, text); the
// column-name convention's other spellings (table.hpp) and format_csv.
#include "gpcomp/table/csv.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "csv_number_oracle.hpp"
#include "gpcomp/runtime/base64.hpp"
#include "gpcomp/runtime/error.hpp"

namespace gpcomp::table {
namespace {

namespace fs = std::filesystem;

using gpcomp::test_support::contains;
using gpcomp::test_support::error_message;


// Each test gets its own directory, so that tests can run in parallel.
class CsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    directory_ = fs::temp_directory_path() /
                 ("gpcomp_test_csv_" + std::string(info->name()) + "_" +
                  std::to_string(std::random_device{}()));
    fs::create_directories(directory_);
  }
  void TearDown() override { fs::remove_all(directory_); }

  // Writes the bytes as they are (binary: \r\n stays \r\n) and returns the path.
  std::string write(const std::string& contents, const std::string& name = "data.csv") {
    const fs::path path = directory_ / name;
    std::ofstream(path, std::ios::binary) << contents;
    return path.string();
  }

  fs::path directory_;
};

TEST_F(CsvTest, ReadsCommentsBlankLinesCrlfQuotedHeaderAndIgnoresTextColumn) {
  const std::string path = write(
      "# robot log, recorded 2024\r\n"                     // 1
      "\r\n"                                               // 2
      "   # indented comment\r\n"                          // 3
      "\"t\", \"q\" ,dq,label,tau\r\n"                     // 4: header
      "0.0, 1.5 ,-2,ok,3\r\n"                              // 5
      "\r\n"                                               // 6
      "# a comment among the rows\r\n"                     // 7
      "1e-3,-0,+2.5,free text; nan abc,4\r\n"              // 8
      "   \t\r\n"                                          // 9
      "2,3,4,x,-1.25");                                    // 10: no final line end

  EXPECT_EQ(read_csv_header(path), (std::vector<std::string>{"t", "q", "dq", "label", "tau"}));

  // Requested in another order than the file's, to check that columns follow the request.
  const CsvColumns csv = read_csv_columns(path, {"tau", "q", "t", "dq"});
  EXPECT_EQ(csv.path, path);
  EXPECT_EQ(csv.column_names, (std::vector<std::string>{"tau", "q", "t", "dq"}));
  ASSERT_EQ(csv.values.rows(), 3);
  ASSERT_EQ(csv.values.cols(), 4);
  const double expected[3][4] = {{3, 1.5, 0.0, -2}, {4, -0.0, 1e-3, 2.5}, {-1.25, 3, 2, 4}};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 4; ++j) EXPECT_EQ(csv.values(i, j), expected[i][j]) << i << "," << j;
  }
  EXPECT_TRUE(std::signbit(csv.values(1, 1)));  // "-0" keeps its sign
  EXPECT_EQ(csv.line_numbers, (std::vector<std::size_t>{5, 8, 10}));
}

// Reading a file in parts (gp-fit under mpirun): for any part count the parts tile the data
// lines, and parsing each, numbered from the '\n's before it, gives the whole-file read's rows and
// line numbers; a bad cell names the same line and text as a whole-file read.
TEST_F(CsvTest, PartsTileTheFileAndKeepLineNumbers) {
  std::string text = "\xEF\xBB\xBF# preamble\n\nt,q,label\n";
  for (int i = 0; i < 40; ++i) {
    text += std::to_string(i) + "," + std::to_string(0.5 * i) + ",row " + std::to_string(i) + (i % 7 == 3 ? "\r\n" : "\n");
    if (i % 11 == 5) text += "# a comment\n\n";
  }
  text += "40,20.5,last";  // no final line end
  const std::string path = write(text);
  const CsvColumns whole = read_csv_columns(path, {"q", "t"});
  const CsvLayout layout = read_csv_layout(path);
  EXPECT_EQ(layout.header_line, 3u);
  EXPECT_EQ(layout.fields, (std::vector<std::string>{"t", "q", "label"}));
  EXPECT_EQ(layout.file_size, text.size());
  EXPECT_EQ(text.substr(layout.data_begin, 2), "0,");
  for (int parts : {1, 2, 3, 7, 50}) {
    std::size_t expected_begin = layout.data_begin, lines_before = 0;
    Eigen::MatrixXd values(0, 2);
    std::vector<std::size_t> line_numbers;
    for (int part = 0; part < parts; ++part) {
      const auto [begin, end] = csv_part(path, layout, part, parts);
      ASSERT_EQ(begin, expected_begin) << parts << " parts, part " << part;
      ASSERT_LE(begin, end);
      ASSERT_TRUE(begin == layout.data_begin || text[begin - 1] == '\n') << "part " << part << " starts mid-line";
      const std::string bytes = read_file_range(path, begin, end);
      ASSERT_EQ(bytes, text.substr(begin, end - begin));
      const CsvColumns piece = parse_csv_lines(bytes, path, layout, {"q", "t"}, layout.header_line + 1 + lines_before);
      values.conservativeResize(values.rows() + piece.values.rows(), 2);
      values.bottomRows(piece.values.rows()) = piece.values;
      line_numbers.insert(line_numbers.end(), piece.line_numbers.begin(), piece.line_numbers.end());
      lines_before += static_cast<std::size_t>(std::count(bytes.begin(), bytes.end(), '\n'));
      expected_begin = end;
    }
    EXPECT_EQ(expected_begin, text.size()) << parts << " parts";
    EXPECT_EQ(values, whole.values) << parts << " parts";
    EXPECT_EQ(line_numbers, whole.line_numbers) << parts << " parts";
  }

  std::string bad = text;
  bad.replace(bad.find("37,18.5"), 7, "37,x8.5");
  const std::string bad_path = write(bad, "bad.csv");
  const std::string expected = error_message([&] { read_csv_columns(bad_path, {"q", "t"}); }, ErrorCode::not_a_number);
  ASSERT_TRUE(contains(expected, "expected a number, found \"x8.5")) << expected;
  const CsvLayout bad_layout = read_csv_layout(bad_path);
  std::string found;
  std::size_t lines_before = 0;
  for (int part = 0; part < 3; ++part) {
    const auto [begin, end] = csv_part(bad_path, bad_layout, part, 3);
    const std::string bytes = read_file_range(bad_path, begin, end);
    try {
      parse_csv_lines(bytes, bad_path, bad_layout, {"q", "t"}, bad_layout.header_line + 1 + lines_before);
    } catch (const Error& e) {
      found = e.what();
      EXPECT_EQ(part, 2);  // the bad row is near the end
    }
    lines_before += static_cast<std::size_t>(std::count(bytes.begin(), bytes.end(), '\n'));
  }
  EXPECT_EQ(found, expected);
  EXPECT_THROW(csv_part(path, layout, 3, 3), Error);
}

TEST_F(CsvTest, ParsesNumberForms) {
  const std::string path = write(
      "v\n"
      "1e-3\n-0\n+2.5\n .5 \n1E3\n5.\n-7\n1.7976931348623157e308\n4.9e-324\n1e-400\n-1e-400\n"
      "0.1000000000000000055511151231257827\n");
  const CsvColumns csv = read_csv_columns(path, {"v"});
  const std::vector<double> expected = {1e-3, -0.0, 2.5, 0.5, 1000.0, 5.0, -7.0,
                                        std::numeric_limits<double>::max(),
                                        std::numeric_limits<double>::denorm_min(), 0.0, -0.0, 0.1};
  ASSERT_EQ(csv.values.rows(), static_cast<Eigen::Index>(expected.size()));
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(csv.values(static_cast<Eigen::Index>(i), 0), expected[i]) << "row " << i;
    EXPECT_EQ(std::signbit(csv.values(static_cast<Eigen::Index>(i), 0)), std::signbit(expected[i]))
        << "row " << i;
  }
}

TEST_F(CsvTest, RoundTripsSeventeenDigitsBitExactly) {
  std::mt19937_64 generator(42);
  std::uniform_real_distribution<double> uniform(-1e6, 1e6);
  std::vector<double> numbers(1000);
  std::string contents = "a\n";
  for (double& x : numbers) {
    x = uniform(generator) * std::pow(10.0, static_cast<int>(generator() % 40) - 20);
    char text[40];
    std::snprintf(text, sizeof text, "%.17g\n", x);
    contents += text;
  }
  const CsvColumns csv = read_csv_columns(write(contents), {"a"});
  ASSERT_EQ(csv.values.rows(), 1000);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(csv.values(i, 0), numbers[static_cast<std::size_t>(i)]);
}

TEST_F(CsvTest, SkipsUtf8ByteOrderMark) {
  const std::string path = write("\xEF\xBB\xBFx,y\n1,2\n");
  EXPECT_EQ(read_csv_header(path), (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(read_csv_columns(path, {"x"}).values(0, 0), 1.0);
}

TEST_F(CsvTest, HeaderAfterLongPreambleIsFound) {
  // More than the 64 KiB block read_csv_header starts with.
  std::string contents;
  for (int i = 0; i < 5000; ++i) contents += "# preamble line " + std::to_string(i) + "\n";
  contents += "alpha,beta\n1,2\n";
  EXPECT_EQ(read_csv_header(write(contents)), (std::vector<std::string>{"alpha", "beta"}));
}

TEST_F(CsvTest, NoRequestedColumnsStillChecksRows) {
  const std::string path = write("a,b\n1,2\n3,4\n");
  EXPECT_EQ(read_csv_columns(path, {}).values.rows(), 2);
  EXPECT_EQ(read_csv_columns(path, {}).values.cols(), 0);
  error_message([&] { read_csv_columns(write("a,b\n1,2\n3\n", "ragged.csv"), {}); },
                ErrorCode::ragged_row);
}

TEST_F(CsvTest, MissingFile) {
  const std::string path = (directory_ / "does_not_exist.csv").string();
  const std::string message = error_message([&] { read_csv_columns(path, {"a"}); },
                                            ErrorCode::file_not_found);
  EXPECT_TRUE(message.starts_with(path + ":0: ")) << message;
  error_message([&] { read_csv_header(path); }, ErrorCode::file_not_found);
}

TEST_F(CsvTest, DirectoryIsNotAFile) {
  const std::string message = error_message([&] { read_csv_columns(directory_.string(), {"a"}); },
                                            ErrorCode::file_not_found);
  EXPECT_TRUE(contains(message, "directory"));
}

TEST_F(CsvTest, EmptyFile) {
  const std::string path = write("");
  EXPECT_TRUE(contains(error_message([&] { read_csv_columns(path, {"a"}); }, ErrorCode::empty_file),
                       path + ":0: "));
  error_message([&] { read_csv_header(path); }, ErrorCode::empty_file);
}

TEST_F(CsvTest, OnlyCommentsAndBlankLines) {
  const std::string path = write("# one\n\n  # three\n \n");
  const std::string message = error_message([&] { read_csv_columns(path, {"a"}); },
                                            ErrorCode::empty_file);
  EXPECT_TRUE(contains(message, path + ":4: "));
  EXPECT_TRUE(contains(message, "no header"));
}

TEST_F(CsvTest, HeaderWithoutRows) {
  const std::string path = write("# comment\nx,y\n# trailing comment\n\n");
  const std::string message = error_message([&] { read_csv_columns(path, {"x"}); },
                                            ErrorCode::too_few_rows);
  EXPECT_TRUE(contains(message, "needs at least 1 row, found 0"));
  EXPECT_TRUE(contains(message, "header on line 2"));
  // min_rows = 0 allows it.
  const CsvColumns csv = read_csv_columns(path, {"x", "y"}, 0);
  EXPECT_EQ(csv.values.rows(), 0);
  EXPECT_EQ(csv.values.cols(), 2);
  EXPECT_TRUE(csv.line_numbers.empty());
}

TEST_F(CsvTest, MinRows) {
  const std::string path = write("x\n1\n2\n3\n");
  EXPECT_EQ(read_csv_columns(path, {"x"}, 3).values.rows(), 3);
  const std::string message = error_message([&] { read_csv_columns(path, {"x"}, 4); },
                                            ErrorCode::too_few_rows);
  EXPECT_TRUE(contains(message, "needs at least 4 rows, found 3"));
  EXPECT_TRUE(message.starts_with(path + ":4: ")) << message;
}

TEST_F(CsvTest, DuplicateColumnName) {
  const std::string path = write("t,q,dq,q\n1,2,3,4\n");
  const std::string message = error_message([&] { read_csv_columns(path, {"t"}); },
                                            ErrorCode::bad_header);
  EXPECT_TRUE(message.starts_with(path + ":1: ")) << message;
  EXPECT_TRUE(contains(message, "'q' (fields 2, 4)"));
  error_message([&] { read_csv_header(path); }, ErrorCode::bad_header);
}

TEST_F(CsvTest, QuotedDuplicateIsStillADuplicate) {
  error_message([&] { read_csv_columns(write("a,\"a\"\n1,2\n"), {"a"}); }, ErrorCode::bad_header);
}

TEST_F(CsvTest, EmptyColumnName) {
  const std::string path = write("# c\na, ,b\n1,2,3\n");
  const std::string message = error_message([&] { read_csv_columns(path, {"a"}); },
                                            ErrorCode::bad_header);
  EXPECT_TRUE(message.starts_with(path + ":2: ")) << message;
  EXPECT_TRUE(contains(message, "field 2 has an empty name"));
  error_message([&] { read_csv_columns(write("a,\"\"\n1,2\n", "quoted.csv"), {"a"}); },
                ErrorCode::bad_header);
  error_message([&] { read_csv_columns(write("a,b,\n1,2,3\n", "trailing.csv"), {"a"}); },
                ErrorCode::bad_header);
}

TEST_F(CsvTest, UnbalancedQuoteInHeader) {
  const std::string message = error_message([&] { read_csv_columns(write("\"a,b\n1,2\n"), {"b"}); },
                                            ErrorCode::bad_header);
  EXPECT_TRUE(contains(message, "unbalanced quote"));
}

TEST_F(CsvTest, MissingColumnListsExistingColumns) {
  const std::string path = write("t,q,dq\n1,2,3\n");
  const std::string message = error_message([&] { read_csv_columns(path, {"q", "tau", "ddq"}); },
                                            ErrorCode::missing_column);
  EXPECT_TRUE(message.starts_with(path + ":1: ")) << message;
  EXPECT_TRUE(contains(message, "'tau', 'ddq'"));
  EXPECT_TRUE(contains(message, "t, q, dq"));
}

TEST_F(CsvTest, ColumnRequestedTwice) {
  error_message([&] { read_csv_columns(write("a,b\n1,2\n"), {"a", "b", "a"}); }, ErrorCode::usage);
}

TEST_F(CsvTest, RaggedRowTooFewFields) {
  const std::string path = write("a,b,c\n1,2,3\n\n4,5\n");
  const std::string message = error_message([&] { read_csv_columns(path, {"a"}); },
                                            ErrorCode::ragged_row);
  EXPECT_TRUE(message.starts_with(path + ":4: ")) << message;
  EXPECT_TRUE(contains(message, "expected 3 fields"));
  EXPECT_TRUE(contains(message, "found 2"));
}

TEST_F(CsvTest, RaggedRowTooManyFields) {
  const std::string path = write("a,b,c\n1,2,3\n4,5,6,7,8\n");
  const std::string message = error_message([&] { read_csv_columns(path, {"b"}); },
                                            ErrorCode::ragged_row);
  EXPECT_TRUE(message.starts_with(path + ":3: ")) << message;
  EXPECT_TRUE(contains(message, "expected 3 fields"));
  EXPECT_TRUE(contains(message, "found 5"));
}

TEST_F(CsvTest, RaggedRowReportedBeforeTheCellItShifts) {
  // The row lacks a field, so "abc" lands in the numeric column b: the cause is the raggedness.
  error_message([&] { read_csv_columns(write("a,b,c\n1,abc\n"), {"b"}); }, ErrorCode::ragged_row);
}

TEST_F(CsvTest, NotANumberNamesLineColumnAndText) {
  const std::string path = write("t,q,dq\n1,2,3\n# c\n4,5,abc\n");
  const std::string message = error_message([&] { read_csv_columns(path, {"t", "dq"}); },
                                            ErrorCode::not_a_number);
  EXPECT_EQ(message, path + ":4: column 'dq' (field 3): expected a number, found \"abc\"");
}

TEST_F(CsvTest, NotANumberCases) {
  for (const std::string cell : {"", "  ", "1.5x", "1.5 x", "1,5;", "+-2", "++2", "+", "-", "0x10",
                                 "1e", "1e+", "\"2\"", "one", "1..2", "--1"}) {
    const std::string path = write("a,b\n1,2\n" + cell + ",3\n");
    const std::string message = error_message([&] { read_csv_columns(path, {"a", "b"}); },
                                              cell == "1,5;" ? ErrorCode::ragged_row
                                                             : ErrorCode::not_a_number);
    if (cell == "1,5;") continue;
    EXPECT_TRUE(message.starts_with(path + ":3: column 'a' (field 1)")) << message;
    std::string trimmed = cell;
    while (!trimmed.empty() && trimmed.back() == ' ') trimmed.pop_back();
    EXPECT_TRUE(contains(message, "found \"" + trimmed + "\"")) << "cell " << cell;
  }
}

TEST_F(CsvTest, NonFiniteNamesLineColumnAndText) {
  for (const std::string cell : {"nan", "NaN", "-nan", "inf", "-inf", "+inf", "Infinity", "1e400",
                                 "-1e999999999999999999999"}) {
    const std::string path = write("x,y\n1,2\n3, " + cell + " \n");
    const std::string message = error_message([&] { read_csv_columns(path, {"x", "y"}); },
                                              ErrorCode::non_finite);
    EXPECT_TRUE(message.starts_with(path + ":3: column 'y' (field 2)")) << message;
    EXPECT_TRUE(contains(message, "\"" + cell + "\""));
  }
}

TEST_F(CsvTest, UnrequestedColumnsMayHoldAnything) {
  const CsvColumns csv = read_csv_columns(write("a,note,b\n1,,2\n3,nan,4\n5,\"x\",6\n"), {"b", "a"});
  ASSERT_EQ(csv.values.rows(), 3);
  EXPECT_EQ(csv.values(2, 0), 6.0);
  EXPECT_EQ(csv.values(2, 1), 5.0);
}

TEST_F(CsvTest, LongCellTextIsShortenedInMessages) {
  const std::string cell(500, 'z');
  const std::string message = error_message([&] { read_csv_columns(write("a\n" + cell + "\n"), {"a"}); },
                                            ErrorCode::not_a_number);
  EXPECT_LT(message.size(), 200u);
  EXPECT_TRUE(contains(message, "...\""));
}

// The in-memory entry points are the same parse: same values, line numbers and messages, with
// the source name where the path would be.
TEST_F(CsvTest, TextInMemoryParsesAsTheFileDoes) {
  const std::string text = "\xEF\xBB\xBF# log\r\nt,q\r\n0,1.5\r\n\r\n1,-2\r\n";
  const CsvColumns from_file = read_csv_columns(write(text), {"q", "t"});
  const CsvColumns in_memory = parse_csv_columns(text, "log.csv", {"q", "t"});
  EXPECT_EQ(in_memory.path, "log.csv");
  EXPECT_TRUE((in_memory.values.array() == from_file.values.array()).all());
  EXPECT_EQ(in_memory.line_numbers, from_file.line_numbers);
  EXPECT_EQ(parse_csv_header(text, "log.csv"), read_csv_header(write(text)));
  EXPECT_EQ(error_message([] { parse_csv_columns("a,b\n1\n", "log.csv", {"a"}); }, ErrorCode::ragged_row),
            "log.csv:2: expected 2 fields as in the header (line 1), found 1");
  error_message([] { parse_csv_columns("", "log.csv", {"a"}); }, ErrorCode::empty_file);
}

// The decimal exponent of a cell may be any size: "47e9223372036854775807" once overflowed the
// reader's exponent sum (1 + INT64_MAX) and came out as 0.0; its neighbour ...806 was refused.
TEST_F(CsvTest, ExponentsBeyondAnyIntegerAreOutOfRange) {
  for (const std::string cell : {"47e9223372036854775807", "47e9223372036854775806", "-1e9223372036854775807",
                                 "1e99999999999999999999999999", "0.0001e9223372036854775807"}) {
    const std::string message = error_message([&] { parse_csv_columns("x\n" + cell + "\n", "log", {"x"}); },
                                              ErrorCode::non_finite);
    EXPECT_EQ(message, "log:2: column 'x' (field 1): value is not finite (or out of the range of a double): \"" + cell + "\"");
  }
  const CsvColumns tiny = parse_csv_columns(
      "x\n0.47e-9223372036854775808\n-470e-9223372036854775807\n1e-99999999999999999999999999\n", "log", {"x"});
  ASSERT_EQ(tiny.values.rows(), 3);
  EXPECT_EQ(tiny.values(0, 0), 0.0);
  EXPECT_FALSE(std::signbit(tiny.values(0, 0)));
  EXPECT_EQ(tiny.values(1, 0), 0.0);
  EXPECT_TRUE(std::signbit(tiny.values(1, 0)));
  EXPECT_EQ(tiny.values(2, 0), 0.0);
}

// The input libFuzzer wrote for that overflow (fuzz_csv, 150 s into a campaign); it is also
// replayed from fuzz/regressions/fuzz_csv/.
TEST_F(CsvTest, FuzzReproducerOfTheExponentOverflowIsRefused) {
  const auto bytes = gpcomp::runtime::base64_decode(
      "IyBnZQpwdCx0YQo0N2UwMDAwMDAwMDAwMDAwMDAwMDAwMDAwMDAwMDAwMDAwMDAwMDAwMDAwMDAwMDAwMDAwMDA5MjIzMzcyMDM2ODU0Nzc1ODA3LCEBACI=");
  ASSERT_TRUE(bytes.has_value());
  const std::string text(bytes->begin(), bytes->end());
  const std::vector<std::string> header = parse_csv_header(text, "log");
  ASSERT_EQ(header, (std::vector<std::string>{"pt", "ta"}));
  const std::string message = error_message([&] { parse_csv_columns(text, "log", header); }, ErrorCode::non_finite);
  EXPECT_TRUE(message.starts_with("log:3: column 'pt' (field 1): value is not finite")) << message;
}

// A random cell for the differential test: mostly number-shaped text with the features that
// decide the verdict (signs, leading zeros, long mantissas, exponents near the double's range and
// near the 64-bit integer limits, padding, trailing junk), the rest bytes from the numbers'
// alphabet and a few others.
std::string random_cell(std::mt19937_64& random) {
  auto pick = [&](std::uint64_t n) { return static_cast<std::size_t>(random() % n); };
  auto digits = [&](std::size_t count) {
    std::string text;
    for (std::size_t i = 0; i < count; ++i) text += static_cast<char>('0' + pick(10));
    return text;
  };
  if (pick(50) == 0) {
    static const char* const kWords[] = {"inf", "-inf", "+Infinity", "infin", "nan", "-NaN", "nan(123)", "nan(",
                                         "nan(-)", "+nan(abc_1)", " INF ", "infinityx"};
    return kWords[pick(12)];
  }
  if (pick(10) < 3) {
    static const char* const kAlphabet = "0123456789+-.eExXpPinfatyINFATY \t\v\n\r,#\"";
    std::string text;
    for (std::size_t i = 0, n = pick(24); i < n; ++i) text += kAlphabet[pick(std::strlen(kAlphabet))];
    if (pick(20) == 0) text += '\0';
    return text;
  }
  std::string text(pick(4) == 0 ? pick(3) : 0, pick(2) ? ' ' : '\t');
  static const char* const kSigns[] = {"", "", "", "-", "+", "+-", "--", "-+"};
  text += kSigns[pick(8)];
  if (pick(4) == 0) text += std::string(pick(30), '0');
  text += digits(pick(6) == 0 ? pick(400) : pick(20));
  if (pick(2)) text += "." + digits(pick(3) == 0 ? pick(60) : pick(5));
  if (pick(3) != 0) {
    text += pick(2) ? 'e' : 'E';
    static const char* const kExponentSigns[] = {"", "+", "-", "-", "+-"};
    text += kExponentSigns[pick(5)];
    static const char* const kExponents[] = {"", "0", "308", "309", "307", "323", "324", "325", "9223372036854775807",
                                             "9223372036854775808", "18446744073709551616", "99999999999999999999999"};
    const std::size_t choice = pick(16);
    if (pick(8) == 0) text += std::string(pick(25), '0');  // zero-padded exponents: e000308
    text += choice < 12 ? std::string(kExponents[choice]) : digits(1 + pick(choice == 15 ? 30 : 3));
  }
  if (pick(10) == 0) text += static_cast<char>(" \txe.+-0"[pick(8)]);
  return text;
}

// 10^6 cells through the reader's number rule and std::strtod (fuzz/csv_number_oracle.hpp has
// the rule of agreement; fuzz_csv_number checks the same on fuzzer-made bytes).
TEST_F(CsvTest, CellNumbersAgreeWithStrtodOnAMillionRandomCells) {
  std::mt19937_64 random(20261223);
  std::size_t accepted = 0, non_finite = 0;
  for (int i = 0; i < 1000000; ++i) {
    const std::string cell = random_cell(random);
    const std::string disagreement = gpcomp::fuzz::csv_number_disagreement(cell);
    ASSERT_TRUE(disagreement.empty()) << disagreement << ": \"" << cell << "\"";
    double value = 0.0;
    const CsvNumber verdict = parse_csv_number(cell, value);
    accepted += verdict == CsvNumber::ok;
    non_finite += verdict == CsvNumber::non_finite;
  }
  // The generator must reach every verdict often, or the agreement above says little.
  EXPECT_GT(accepted, 100000u);
  EXPECT_GT(non_finite, 10000u);
  EXPECT_GT(1000000u - accepted - non_finite, 100000u);
}

// ---------------------------------------------------------------- column names (table.hpp)

TEST(ColumnNames, JointColumnsAndTheirOtherSpellings) {
  EXPECT_EQ(joint_column("q", 1), "q_1");
  EXPECT_EQ(joint_column("residual", "elbow"), "residual_elbow");
  EXPECT_EQ(other_spellings("q_1"), (std::vector<std::string>{"q1", "q"}));
  EXPECT_EQ(other_spellings("q1"), (std::vector<std::string>{"q_1", "q"}));
  EXPECT_EQ(other_spellings("q"), (std::vector<std::string>{"q_1", "q1"}));
  EXPECT_EQ(other_spellings("ddq_des2"), (std::vector<std::string>{"ddq_des_2"}));  // a bare name is joint 1's only
  EXPECT_EQ(other_spellings("residual_12"), (std::vector<std::string>{"residual12"}));
  EXPECT_TRUE(other_spellings("x_01").empty());
  EXPECT_TRUE(other_spellings("3").empty());
}

TEST(ColumnNames, FindColumnTriesTheOtherSpellingOnlyWhenTheNameIsAbsent) {
  const std::vector<std::string> old_planar2 = {"t", "q1", "q2", "residual1"};
  std::vector<ColumnSpelling> respelled;
  EXPECT_EQ(find_column(old_planar2, "q_2", &respelled), 2u);
  EXPECT_EQ(find_column(old_planar2, "t", &respelled), 0u);
  ASSERT_EQ(respelled.size(), 1u);
  EXPECT_EQ(respelled[0].requested, "q_2");
  EXPECT_EQ(respelled[0].found, "q2");
  // Two joints: a bare q is no joint's column, and q_1 is not a bare q.
  EXPECT_FALSE(find_column(old_planar2, "q").has_value());
  EXPECT_FALSE(find_column({"q", "q_2"}, "q_1").has_value());
  // One joint (the old pendulum): bare names are joint 1's, both ways.
  EXPECT_EQ(find_column({"t", "q", "residual"}, "q_1"), 1u);
  EXPECT_EQ(find_column({"t", "q_1", "residual_1"}, "residual"), 2u);
  EXPECT_EQ(find_column({"t", "q_1"}, "q1"), 1u);
  // The exact name wins over another spelling.
  EXPECT_EQ(find_column({"q1", "q_1"}, "q_1"), 1u);
  EXPECT_FALSE(find_column({"t"}, "tau").has_value());
}

TEST(ColumnNames, TableColumnByNameOrMissingColumn) {
  Table table{{"t", "q_1"}, Eigen::MatrixXd(2, 2)};
  table.values << 0.0, 1.0, 0.1, 2.0;
  EXPECT_EQ(table.index_of("q_1"), 1u);
  EXPECT_FALSE(table.index_of("q").has_value());
  EXPECT_EQ(table.column("q")(1), 2.0);
  const std::string message = error_message([&] { table.column("tau"); }, ErrorCode::missing_column);
  EXPECT_TRUE(contains(message, "'tau'") && contains(message, "t, q_1")) << message;
}

TEST_F(CsvTest, OldFileIsReadWithNewNames) {
  const std::string path = write("# gp-sim generate planar2 (before the column convention)\n"
                                 "t,q1,q2,residual1,residual2\n0,1,2,3,4\n");
  const CsvColumns csv = read_csv_columns(path, {"q_1", "q_2", "residual_2"});
  EXPECT_EQ(csv.column_names, (std::vector<std::string>{"q_1", "q_2", "residual_2"}));
  EXPECT_EQ(csv.values, (Eigen::MatrixXd(1, 3) << 1, 2, 4).finished());
  ASSERT_EQ(csv.respelled.size(), 3u);
  EXPECT_EQ(csv.respelled[2].found, "residual2");
  const std::string note = spelling_note(csv.path, csv.respelled);
  EXPECT_TRUE(note.starts_with("note: " + path + ": column q_1 read as q1, q_2 as q2")) << note;
  EXPECT_EQ(note.find('\n'), std::string::npos);
  // The old pendulum's bare names.
  const CsvColumns pendulum = read_csv_columns(write("t,q,dq,residual\n0,1,2,3\n", "pendulum.csv"), {"q_1", "residual_1"});
  EXPECT_EQ(pendulum.values, (Eigen::MatrixXd(1, 2) << 1, 3).finished());
}

TEST_F(CsvTest, NewFileIsReadWithOldNames) {
  const std::string path = write("t,q_1,q_2,residual_1\n0,1,2,3\n5,6,7,8\n");
  const CsvColumns csv = read_csv_columns(path, {"q2", "residual1"});
  EXPECT_EQ(csv.column_names, (std::vector<std::string>{"q2", "residual1"}));
  EXPECT_EQ(csv.values, (Eigen::MatrixXd(2, 2) << 2, 3, 7, 8).finished());
  EXPECT_EQ(csv.respelled.size(), 2u);
  const CsvColumns exact = read_csv_columns(path, {"q_1", "t"});
  EXPECT_TRUE(exact.respelled.empty());
  EXPECT_EQ(spelling_note(path, exact.respelled), "");
  // A single joint's bare name (the old pendulum commands) on a new file.
  const CsvColumns bare = read_csv_columns(write("t,q_1,residual_1\n0,1,2\n", "pendulum.csv"), {"q", "residual"});
  EXPECT_EQ(bare.values, (Eigen::MatrixXd(1, 2) << 1, 2).finished());
  // Two spellings of one column are one column requested twice.
  error_message([&] { read_csv_columns(path, {"q_1", "q1"}); }, ErrorCode::usage);
}

TEST_F(CsvTest, GenuinelyMissingColumnStillNamesFileAndColumn) {
  const std::string path = write("t,q_1,q_2\n0,1,2\n");
  const std::string message = error_message([&] { read_csv_columns(path, {"q_1", "q_3", "dq1"}); },
                                            ErrorCode::missing_column);
  EXPECT_TRUE(message.starts_with(path + ":1: ")) << message;
  EXPECT_TRUE(contains(message, "no column 'q_3', 'dq1'")) << message;
  EXPECT_TRUE(contains(message, "the columns are: t, q_1, q_2")) << message;
  // Two joints: bare q is no column of theirs.
  error_message([&] { read_csv_columns(path, {"q"}); }, ErrorCode::missing_column);
}

TEST_F(CsvTest, PartsOfAFileFindTheOtherSpellingToo) {
  const std::string path = write("t,q1\n0,1\n2,3\n");
  const CsvLayout layout = read_csv_layout(path);
  const CsvColumns lines = parse_csv_lines("2,3\n", path, layout, {"q_1"}, layout.header_line + 2);
  EXPECT_EQ(lines.values(0, 0), 3.0);
  EXPECT_EQ(lines.respelled.size(), 1u);
}

TEST(FormatCsv, WritesShortestRoundTripNumbersAndReadsBack) {
  Table table{{"t", "q_1"}, Eigen::MatrixXd(2, 2)};
  table.values << 0.1, -2.5e-300, 1.0 / 3.0, 7.0;
  const std::string text = format_csv(table, "made by a test");
  EXPECT_EQ(text, "# made by a test\nt,q_1\n0.1,-2.5e-300\n0.3333333333333333,7\n");
  EXPECT_EQ(format_csv(table, "").substr(0, 6), "t,q_1\n");
  const CsvColumns back = parse_csv_columns(text, "text", {"t", "q_1"});
  EXPECT_EQ(back.values, table.values);
  table.column_names.pop_back();
  error_message([&] { format_csv(table, ""); }, ErrorCode::usage);
}

}  // namespace
}  // namespace gpcomp::table
