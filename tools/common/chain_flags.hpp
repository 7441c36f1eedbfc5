// The flags that pick a chain out of a URDF and set its gravity, for the tools that read one
// (gp-fit --basis rbd, gp-residual): --base, --tip, --gravity, with one spelling and one help.
// `context` leads each help text ("--basis rbd: "), or nothing.
#pragma once

#include <cctype>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "gpcomp/options/residual_settings.hpp"

namespace gpcomp::tools {

inline void add_chain_flags(CLI::App& app, options::ChainSettings& chain, const std::string& context = "") {
  const auto help = [&](std::string text) {
    if (context.empty()) text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
    return context + text;
  };
  app.add_option("--base", chain.base, help("base link of the chain (default: the URDF's root link)"));
  app.add_option("--tip", chain.tip, help("tip link of the chain (default: the only leaf link)"));
  app.add_option("--gravity", chain.gravity, help("gravity in the base frame [m/s^2]"))->delimiter(',')->expected(3)->capture_default_str();
}

}  // namespace gpcomp::tools
