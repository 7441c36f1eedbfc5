// What the tools' HTML reports share (gp-eval, gp-cv): finding gnuplot and running one script that
// draws every plot (its preamble and each plot's terminal and style), quoting for gnuplot, the page
// frame (head, stylesheet, the per-output plot sections with gnuplot's SVG files inlined, the
// browser-test hook), HTML escaping, and writing the report folder so that a failed run leaves
// nothing half-written. The tools never draw: every plot is a gnuplot SVG.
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

// A gnuplot single-quoted string: no escapes inside, a quote is doubled, line breaks become spaces.
std::string gp_quote(std::string_view text);

// The shortest text that reads back as the same double.
std::string shortest(double value);

// One plot of a report: gnuplot draws it into `file`; the page shows it as a figure.
struct Plot {
  std::string file;     // SVG file written by gnuplot
  std::string title;    // also the figure's accessible name
  std::string caption;  // how to read it
  bool wide = false;    // the page's full width instead of one column
};

// The plots of one output, a section of the page, and notes on the plots left out (and why).
struct OutputPlots {
  std::string name;
  std::vector<Plot> plots;
  std::vector<std::string> notes;
};

// A report's plots are drawn by one gnuplot script run in `directory`, where its data files are:
// plot_script_start(directory), then per plot plot_start(...) and its own settings and plot
// command, then run_plot_script.
std::string plot_script_start(const std::filesystem::path& directory);

// The start of one plot in the script: reset, an SVG terminal of that size with the reports'
// common style, the plot's output file and title.
std::string plot_start(const Plot& plot, int width, int height);

// Ends `script`, writes it as directory/plots.gp and runs `program` on it there, stdout and stderr
// into directory/gnuplot.log; a failure throws gpcomp::Error(io) with the end of that log.
void run_plot_script(const std::string& program, const std::filesystem::path& directory, std::string script);

// ------------------------------------------------------------ HTML

std::string html_escape(std::string_view text);

// What sets one tool's report page apart; the frame around it is the same for every tool.
struct PageFrame {
  std::string tool;        // "gp-eval": the page's generator, and the start of its title
  std::string title;       // the rest of the window title, after "<tool>: " (plain text)
  std::string heading;     // the <h1> (plain text)
  int figure_basis = 0;    // a plot column's width before the row's free space is shared out (CSS px)
  int figure_max = 0;      // and its widest
  std::string tool_css;    // stylesheet rules for the tool's own elements
};

// The whole self-contained page: head and stylesheet, <h1>, `content` (the tool's HTML), a section
// per output with its plots inlined from `plot_dir` (gnuplot's SVG files) and its notes, and the
// browser-test hook. The page needs no script to show: its one script, last in <body>, records how
// many `figure svg` elements the browser laid out (body attribute data-rendered-plots) beside the
// body's data-expected-plots, for the headless-browser test.
std::string html_page(const PageFrame& frame, std::string_view content, const std::vector<OutputPlots>& plots,
                      const std::filesystem::path& plot_dir);

// The row of a page's information table that names the tool and its version.
std::string tool_row(std::string_view tool);

}  // namespace gpcomp::tools::report
