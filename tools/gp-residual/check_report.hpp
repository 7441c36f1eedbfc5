// gp-residual --report-dir: the convention check as a report folder, check.json and report.html
// with, per joint, the measured torque against the nominal model's (before) and, where the
// check suggests another mapping, against the nominal torque under it (after). gnuplot draws
// the plots (SVG, inlined); the folder appears complete or not at all.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "gpcomp/dynamics/convention_check.hpp"
#include "gpcomp/dynamics/residual_log.hpp"

namespace gpcomp::tools {

void write_check_report(const std::filesystem::path& dir, const nlohmann::json& check, const dynamics::ConventionReport& report,
                        const dynamics::ResidualTable& table, const std::string& log_name, const std::string& gnuplot);

}  // namespace gpcomp::tools
