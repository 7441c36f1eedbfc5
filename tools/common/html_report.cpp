#include "common/html_report.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "gpcomp/runtime/atomic_file.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/csv.hpp"
#include "gpcomp/runtime/version.hpp"

extern char** environ;

namespace gpcomp::tools::report {

namespace fs = std::filesystem;

// ------------------------------------------------------------ files

std::string read_text_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::io, "cannot read '" + path.string() + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void write_plain_file(const fs::path& path, const std::string& contents) {
  std::ofstream out(path, std::ios::binary);
  out << contents;
  out.close();
  if (!out) throw Error(ErrorCode::io, "cannot write '" + path.string() + "'");
}

TemporaryDirectory::TemporaryDirectory(const std::string& prefix) {
  std::error_code ec;
  fs::path base = fs::temp_directory_path(ec);
  if (ec) base = "/tmp";
  std::string pattern = (base / std::string(prefix).append("-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw Error(ErrorCode::io, "cannot create a temporary folder in '" + base.string() + "': " + std::strerror(errno));
  }
  path_ = pattern;
}

TemporaryDirectory::~TemporaryDirectory() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void write_report_folder(const fs::path& dir_given, const std::vector<std::pair<std::string, std::string>>& files) {
  const fs::path dir = dir_given.has_filename() ? dir_given : dir_given.parent_path();  // "out/" -> "out"
  const auto write_into = [&](const fs::path& folder) {
    for (const auto& [name, contents] : files) gpcomp::runtime::write_file_atomically((folder / name).string(), contents);
  };
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw Error(ErrorCode::io, "the report folder '" + dir.string() + "' is not a folder");
    write_into(dir);
    return;
  }
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) throw Error(ErrorCode::io, "cannot create the report folder '" + dir.string() + "': " + ec.message());

  // A new folder: fill it under a hidden name beside it, then rename it into place. (Built with
  // append: GCC 12 warns falsely about `"." + std::string`, its bug 105651.)
  fs::path staging;
  for (int attempt = 0;; ++attempt) {
    std::string name(".");
    name.append(dir.filename().string()).append(".tmp-").append(std::to_string(::getpid()));
    name.append("-").append(std::to_string(attempt));
    staging = parent / name;
    if (fs::create_directory(staging, ec)) break;
    if (ec || attempt >= 100) {
      throw Error(ErrorCode::io, "cannot create the report folder '" + dir.string() + "': " +
                                     (ec ? ec.message() : std::string("no free temporary name")));
    }
  }
  try {
    write_into(staging);
    if (::rename(staging.c_str(), dir.c_str()) != 0) {
      const int reason = errno;
      if (reason != EEXIST && reason != ENOTEMPTY) {
        throw Error(ErrorCode::io, "cannot create the report folder '" + dir.string() + "': " + std::strerror(reason));
      }
      write_into(dir);  // someone else created the folder meanwhile: write into it, file by file
      fs::remove_all(staging, ec);
    }
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
}

// ------------------------------------------------------------ gnuplot

std::string find_program(const std::string& name) {
  if (name.find('/') != std::string::npos) return ::access(name.c_str(), X_OK) == 0 ? name : std::string();
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/local/bin:/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / name;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return {};
}

std::string require_gnuplot(const std::string& name, std::string_view alternatives) {
  std::string program = find_program(name);
  if (program.empty()) {
    throw Error(ErrorCode::file_not_found,
                std::string("gnuplot ('")
                    .append(name)
                    .append("') not found: the HTML report draws its plots with it. Install it (Debian: apt-get "
                            "install gnuplot-nox, or bash tools/install-deps.sh), name it with --gnuplot, or ")
                    .append(alternatives));
  }
  return program;
}

CLI::Option* add_gnuplot_option(CLI::App& app, std::string& program) {
  return app.add_option("--gnuplot", program, "gnuplot program that draws the report's plots")->capture_default_str();
}

namespace {

// Runs `program script` in `directory`, stdout and stderr into directory/gnuplot.log; a failure
// throws gpcomp::Error(io) with the end of that log.
void run_gnuplot(const std::string& program, const fs::path& directory, const std::string& script) {
  const fs::path log = directory / "gnuplot.log";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  const std::string script_path = (directory / script).string();
  std::vector<char*> argv = {const_cast<char*>(program.c_str()), const_cast<char*>(script_path.c_str()), nullptr};
  pid_t pid = 0;
  const int spawned = ::posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) throw Error(ErrorCode::io, "cannot run '" + program + "': " + std::strerror(spawned));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw Error(ErrorCode::io, "waiting for gnuplot failed: " + std::string(std::strerror(errno)));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string output;
    try {
      output = read_text_file(log);
    } catch (const Error&) {
    }
    if (output.size() > 2000) output = std::string("...").append(output.substr(output.size() - 2000));
    std::ostringstream message;
    message << "gnuplot (" << program << ") failed";
    if (WIFEXITED(status)) message << " with exit status " << WEXITSTATUS(status);
    message << " while drawing the report plots:\n" << output;
    throw Error(ErrorCode::io, message.str());
  }
}

// The reports' common plot style, after an SVG terminal of that size.
std::string svg_terminal(int width, int height) {
  std::ostringstream script;
  script << "reset\n"
         << "set terminal svg size " << width << "," << height
         << " noenhanced font 'sans,12' linewidth 1.2 background rgb '#ffffff'\n"
         << "set grid back lc rgb '#dddddd' lw 0.8\n"
         << "set border lc rgb '#555555'\n"
         << "set key opaque box lc rgb '#bbbbbb'\n";
  return script.str();
}

}  // namespace

std::string gp_quote(std::string_view text) {
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'') quoted.append("''");
    else if (c == '\n' || c == '\r') quoted.push_back(' ');
    else quoted.push_back(c);
  }
  quoted.push_back('\'');
  return quoted;
}

std::string shortest(double value) { return table::shortest_number(value); }

std::string plot_script_start(const fs::path& directory) {
  return std::string("set encoding utf8\ncd ").append(gp_quote(directory.string())).append("\n");
}

std::string plot_start(const Plot& plot, int width, int height) {
  return svg_terminal(width, height)
      .append("set output ").append(gp_quote(plot.file)).append("\n")
      .append("set title ").append(gp_quote(plot.title)).append("\n");
}

void run_plot_script(const std::string& program, const fs::path& directory, std::string script) {
  script.append("unset output\n");  // gnuplot completes the last SVG file when its output closes
  write_plain_file(directory / "plots.gp", script);
  run_gnuplot(program, directory, "plots.gp");
}

// ------------------------------------------------------------ HTML

std::string html_escape(std::string_view text) {
  std::string escaped;
  for (char c : text) {
    switch (c) {
      case '&': escaped.append("&amp;"); break;
      case '<': escaped.append("&lt;"); break;
      case '>': escaped.append("&gt;"); break;
      case '"': escaped.append("&quot;"); break;
      case '\'': escaped.append("&#39;"); break;
      default: escaped.push_back(c);
    }
  }
  return escaped;
}

namespace {

void replace_all(std::string& text, std::string_view from, std::string_view to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
}

// gnuplot's SVG file as an element to inline: without the XML prolog, with its element ids
// prefixed (every gnuplot SVG defines the same ids, which must be unique in one page) and the
// plot title as its <title>.
std::string inline_svg(const fs::path& file, const std::string& prefix, const std::string& title) {
  std::string svg = read_text_file(file);
  const std::size_t start = svg.find("<svg");
  if (start == std::string::npos) throw Error(ErrorCode::io, "gnuplot wrote no SVG to '" + file.string() + "'");
  svg.erase(0, start);
  // The plot groups: an opaque key makes gnuplot draw them twice with the same id, and their ids
  // and "gnuplot_plot_N" tooltips serve only gnuplot's own mouse script, which is not embedded.
  replace_all(svg, "<g id=\"gnuplot_plot_", "<g class=\"gnuplot_plot_");
  for (std::size_t at = svg.find("<title>gnuplot_plot_"); at != std::string::npos; at = svg.find("<title>gnuplot_plot_", at)) {
    const std::size_t end = svg.find("</title>", at);
    if (end == std::string::npos) break;
    svg.erase(at, end + std::strlen("</title>") - at);
  }
  for (const char* quote : {"'", "\""}) {
    replace_all(svg, std::string("id=").append(quote), std::string("id=").append(quote).append(prefix));
    replace_all(svg, std::string("href=").append(quote).append("#"),
                std::string("href=").append(quote).append("#").append(prefix));
  }
  replace_all(svg, "url(#", std::string("url(#").append(prefix));
  replace_all(svg, "<title>Gnuplot</title>", std::string("<title>").append(html_escape(title)).append("</title>"));
  replace_all(svg, "<svg ", std::string("<svg role=\"img\" class=\"plot\" "));
  return svg;
}

// The page's only script, placed last in <body>: it records how many `figure svg` elements the
// browser laid out, for the headless-browser test.
const char* plot_count_script() {
  return "<script>\n"
         "(function () {\n"
         "  var n = 0;\n"
         "  document.querySelectorAll('figure svg').forEach(function (s) {\n"
         "    var r = s.getBoundingClientRect();\n"
         "    if (r.width > 0 && r.height > 0) n++;\n"
         "  });\n"
         "  document.body.setAttribute('data-rendered-plots', String(n));\n"
         "})();\n"
         "</script>\n";
}

// The page's stylesheet: the frame's rules, then the tool's.
std::string stylesheet(const PageFrame& frame) {
  std::ostringstream css;
  css << "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:24px auto;max-width:1140px;"
         "color:#222;padding:0 12px}\n"
         "h1{font-size:1.5em;margin-bottom:4px}h2{font-size:1.2em;margin-top:28px;border-bottom:1px solid #ddd}\n"
         "table{border-collapse:collapse;margin:8px 0;font-size:0.92em}\n"
         "td,th{border:1px solid #ddd;padding:3px 9px}th{background:#f4f4f4;text-align:left}\n"
         "td.num{text-align:right;font-variant-numeric:tabular-nums}\n"
         "code{font-size:0.95em}.note{color:#8a5a00}\n"
         ".plots{display:flex;flex-wrap:wrap;gap:12px}\n"
      << "figure{margin:0;flex:1 1 " << frame.figure_basis << "px;max-width:" << frame.figure_max
      << "px}figure.wide{flex-basis:100%;max-width:100%}\n"
         "figure svg{width:100%;height:auto;display:block}\n"
         "figcaption{font-size:0.85em;color:#555;margin-top:2px}\n"
      << frame.tool_css;
  return css.str();
}

// One output's section: its plots side by side, then the notes on those left out.
std::string output_section(std::size_t output, const OutputPlots& plots, const fs::path& plot_dir) {
  std::ostringstream h;
  h << "<section class=\"output\" id=\"output-" << output << "\">\n<h2>Output " << html_escape(plots.name)
    << "</h2>\n<div class=\"plots\">\n";
  for (std::size_t k = 0; k < plots.plots.size(); ++k) {
    const Plot& p = plots.plots[k];
    // Element ids unique in the page: p<output>-<plot>-.
    const std::string prefix = std::string("p").append(std::to_string(output)).append("-").append(std::to_string(k)).append("-");
    h << "<figure" << (p.wide ? " class=\"wide\"" : "") << ">\n"
      << inline_svg(plot_dir / p.file, prefix, p.title) << "\n<figcaption>" << html_escape(p.caption)
      << "</figcaption>\n</figure>\n";
  }
  h << "</div>\n";
  for (const std::string& note : plots.notes) h << "<p class=\"note\">" << html_escape(note) << "</p>\n";
  h << "</section>\n";
  return h.str();
}

}  // namespace

std::string html_page(const PageFrame& frame, std::string_view content, const std::vector<OutputPlots>& plots,
                      const fs::path& plot_dir) {
  std::size_t plot_count = 0;
  for (const OutputPlots& p : plots) plot_count += p.plots.size();
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"generator\" content=\"" << html_escape(frame.tool) << " " << html_escape(gpcomp::version())
    << "\">\n<title>" << html_escape(frame.tool) << ": " << html_escape(frame.title) << "</title>\n"
    << "<style>\n" << stylesheet(frame) << "</style>\n</head>\n"
    << "<body data-expected-plots=\"" << plot_count << "\">\n"
    << "<h1>" << html_escape(frame.heading) << "</h1>\n"
    << content;
  for (std::size_t o = 0; o < plots.size(); ++o) h << output_section(o, plots[o], plot_dir);
  h << plot_count_script() << "</body>\n</html>\n";
  return h.str();
}

std::string tool_row(std::string_view tool) {
  return std::string("<tr><th>tool</th><td>")
      .append(html_escape(tool)).append(" ").append(html_escape(gpcomp::version())).append("</td></tr>\n");
}

}  // namespace gpcomp::tools::report
