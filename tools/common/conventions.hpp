// The flags every gpcomp tool spells and means the same way (docs/reference/conventions.md): --out FILE (the main
// file a tool writes), --report-dir DIR (its report), --quiet, --json, --threads N, --seed S and
// --version (run_command_line). Each add_* below names the flag and states its meaning once; the
// caller adds what the flag does in that tool. Older spellings stay accepted through
// add_deprecated_alias, hidden from --help, with a one-line note on stderr when used.
#pragma once

#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "gpcomp/runtime/atomic_file.hpp"
#include "gpcomp/runtime/error.hpp"

namespace gpcomp::tools {

// One default for every tool's --seed, so that the same command line means the same draws.
inline constexpr std::uint64_t default_seed = 0;

// "TEXT (DETAIL)", or TEXT alone when DETAIL is empty.
inline std::string with_detail(std::string text, const std::string& detail) {
  if (!detail.empty()) text.append(" (").append(detail).append(")");
  return text;
}

inline CLI::Option* add_out_option(CLI::App& app, std::string& out, const std::string& what) {
  return app.add_option("--out", out, what)->type_name("FILE");
}

inline CLI::Option* add_report_dir_option(CLI::App& app, std::string& report_dir, const std::string& what) {
  return app.add_option("--report-dir", report_dir, what)->type_name("DIR");
}

// detail: what the tool would otherwise write on stderr.
inline CLI::Option* add_quiet_flag(CLI::App& app, bool& quiet, const std::string& detail) {
  return app.add_flag("--quiet", quiet, with_detail("No progress or summary on stderr; notes, warnings and errors remain", detail));
}

// detail: what the JSON object holds.
inline CLI::Option* add_json_flag(CLI::App& app, bool& json, const std::string& detail) {
  return app.add_flag("--json", json, with_detail("Print one JSON object on stdout instead of the text summary", detail));
}

// detail: what the threads work on. Default 0; the library's `threads` options mean the same.
inline CLI::Option* add_threads_option(CLI::App& app, int& threads, const std::string& detail) {
  threads = 0;
  return app.add_option("--threads", threads, with_detail("N worker threads, 0 = all cores", detail))
      ->type_name("N")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
}

// detail: what the seed draws. The default is default_seed in every tool.
inline CLI::Option* add_seed_option(CLI::App& app, std::uint64_t& seed, const std::string& detail) {
  seed = default_seed;
  return app.add_option("--seed", seed, with_detail("Seed of the random draws; the same seed, the same result", detail))
      ->type_name("S")
      ->capture_default_str();
}

// --json where the main file would go to standard output too: a usage error unless --out is given.
inline void require_out_for_json(bool json, const std::string& out) {
  if (json && out.empty()) throw Error(ErrorCode::usage, "--json prints a summary on stdout; give --out for the data set");
}

// The main file to --out, atomically (a failed run leaves no partial file), or to standard output
// when --out is not given.
inline void write_out(const std::string& out, const std::string& text) {
  if (!out.empty()) {
    runtime::write_file_atomically(out, text);
    return;
  }
  std::cout << text << std::flush;
  if (!std::cout) throw Error(ErrorCode::io, "cannot write to standard output");
}

// The value of an older spelling lands where the new one's would: replacing a single value,
// appended to a list (gp-cv's repeatable --kernel).
inline void assign_alias_value(std::string& target, const std::string& value) { target = value; }
inline void assign_alias_value(std::vector<std::string>& target, const std::string& value) { target.push_back(value); }

// `old_name` as a hidden alias of `new_name`: it sets `target` as `new_name` would and prints
// "<tool>: note: OLD is deprecated; use NEW" once per use. speaks = false (MPI processes but the
// first): no note, as run_command_line prints nothing there either.
template <typename Target>
CLI::Option* add_deprecated_alias(CLI::App& app, const std::string& tool, const std::string& old_name,
                                  const std::string& new_name, Target& target, bool speaks = true) {
  const std::string note = tool + ": note: " + old_name + " is deprecated; use " + new_name;
  return app
      .add_option_function<std::string>(
          old_name,
          [&target, note, speaks](const std::string& value) {
            assign_alias_value(target, value);
            if (speaks) std::cerr << note << '\n';
          },
          "Deprecated spelling of " + new_name)
      ->group("");  // not in --help: the help shows one convention
}

}  // namespace gpcomp::tools
