// The part every gpcomp command-line tool shares: parse with CLI11, then run, turning errors into
// "<tool>: error: ..." on stderr (library field names shown as flags: flag_names.hpp) and the exit
// codes of gpcomp::ErrorCode (2 for a bad command line).
#pragma once

#include <exception>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include "common/flag_names.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/version.hpp"

namespace gpcomp::tools {

// The command line as typed, arguments joined by spaces (for the model's provenance).
inline std::string command_line(int argc, char** argv) {
  std::string text;
  for (int i = 0; i < argc; ++i) text.append(i > 0 ? " " : "").append(argv[i]);
  return text;
}

// speaks = false (every MPI process but the first, which says the same): no help, version or
// error text, only the exit code.
inline int run_command_line(CLI::App& app, const std::string& tool, int argc, char** argv,
                            const std::function<int()>& run, bool speaks = true) {
  std::ostringstream silent;
  std::ostream& out = speaks ? std::cout : silent;
  std::ostream& err = speaks ? std::cerr : silent;
  app.set_version_flag("--version", gpcomp::version());
  app.failure_message([tool](const CLI::App*, const CLI::Error& e) {
    return std::string(tool).append(": error: ").append(e.what()).append("\nRun with --help for more information.\n");
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e, out, err);  // prints help, version or the error
    return code == 0 ? 0 : static_cast<int>(ErrorCode::usage);
  }
  try {
    return run();
  } catch (const Error& e) {
    err << tool << ": error: " << with_flag_names(e.what()) << '\n';
    return e.exit_code();
  } catch (const std::exception& e) {
    err << tool << ": error: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace gpcomp::tools
