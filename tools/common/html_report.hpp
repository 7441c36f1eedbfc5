// What the tools' HTML reports share (gp-eval, gp-cv): finding and running gnuplot on a script in
// a temporary folder, quoting for gnuplot, inlining gnuplot's SVG files into one self-contained
// page, HTML escaping, the browser-test hook, and writing the report folder so that a failed run
// leaves nothing half-written. The tools never draw: every plot is a gnuplot SVG.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

namespace gpcomp::tools::report {

// ------------------------------------------------------------ files

std::string read_text_file(const std::filesystem::path& path);  // gpcomp::Error(io) if unreadable
void write_plain_file(const std::filesystem::path& path, const std::string& contents);

// A fresh private folder under the system's temporary directory (named `<prefix>-XXXXXX`),
// removed with its contents.
class TemporaryDirectory {
 public:
  explicit TemporaryDirectory(const std::string& prefix);
  ~TemporaryDirectory();
  TemporaryDirectory(const TemporaryDirectory&) = delete;
  TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Writes the report files (name, contents) into `dir`. A folder that does not exist yet is
// filled under a temporary name beside it and renamed into place, so it appears complete or not
// at all; into an existing folder every file is written atomically (temporary file, fsync,
// rename), other files there are kept. Throws gpcomp::Error(io).
void write_report_folder(const std::filesystem::path& dir,
                         const std::vector<std::pair<std::string, std::string>>& files);

// ------------------------------------------------------------ gnuplot

// The program to run: `name` itself when it holds a '/', else the first executable in PATH; empty
// when there is none.
std::string find_program(const std::string& name);

// find_program(name), or gpcomp::Error(file_not_found) saying how to get gnuplot; `alternatives`
// completes "... name it with --gnuplot, or " (e.g. "pass --no-html (report.json only)").
std::string require_gnuplot(const std::string& name, std::string_view alternatives);

// Adds the --gnuplot option (the program that draws the report's plots) to `app`.
CLI::Option* add_gnuplot_option(CLI::App& app, std::string& program);

// Runs `program script` in `directory`, stdout and stderr into directory/gnuplot.log; a failure
// throws gpcomp::Error(io) with the end of that log.
void run_gnuplot(const std::string& program, const std::filesystem::path& directory, const std::string& script);

// A gnuplot single-quoted string: no escapes inside, a quote is doubled, line breaks become spaces.
std::string gp_quote(std::string_view text);

// The start of one plot in a gnuplot script: reset, an SVG terminal of that size, the common style.
std::string svg_terminal(int width, int height);

// The shortest text that reads back as the same double.
std::string shortest(double value);

// ------------------------------------------------------------ HTML

std::string html_escape(std::string_view text);
void replace_all(std::string& text, std::string_view from, std::string_view to);

// gnuplot's SVG file as an element to inline: without the XML prolog, with its element ids
// prefixed (every gnuplot SVG defines the same ids, which must be unique in one page) and the
// plot title as its <title>.
std::string inline_svg(const std::filesystem::path& file, const std::string& prefix, const std::string& title);

// The page's only script, placed last in <body>: it records how many `figure svg` elements the
// browser laid out (body attribute data-rendered-plots) for the headless-browser test, beside the
// body's data-expected-plots. The page needs no script to show.
const char* plot_count_script();

}  // namespace gpcomp::tools::report
