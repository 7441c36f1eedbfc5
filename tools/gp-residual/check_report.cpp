#include "check_report.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "common/html_report.hpp"

namespace gpcomp::tools {
namespace {

namespace fs = std::filesystem;
namespace report = gpcomp::tools::report;

constexpr Eigen::Index kMaxPoints = 1000;  // rows drawn per plot, spread over the log

// One scatter of measured against nominal torque, with y = x, as data file and script lines.
report::Plot scatter(std::ostringstream& script, const fs::path& dir, const std::string& stem, const std::string& title,
                     const std::string& caption, const Eigen::Ref<const Eigen::VectorXd>& nominal,
                     const Eigen::Ref<const Eigen::VectorXd>& measured) {
  const Eigen::Index rows = nominal.size(), points = std::min(rows, kMaxPoints);
  std::string data;
  for (Eigen::Index k = 0; k < points; ++k) {
    const Eigen::Index r = k * rows / points;
    data.append(report::shortest(nominal[r])).append(" ").append(report::shortest(measured[r])).append("\n");
  }
  report::write_plain_file(dir / (stem + ".dat"), data);
  double lo = std::min(nominal.minCoeff(), measured.minCoeff()), hi = std::max(nominal.maxCoeff(), measured.maxCoeff());
  if (!(hi > lo)) {
    lo -= 1.0;
    hi += 1.0;
  }
  const double pad = 0.04 * (hi - lo);
  report::Plot plot{stem + ".svg", title, caption, false};
  script << report::plot_start(plot, 380, 380) << "set size square\nset xlabel 'nominal torque [N m]'\nset ylabel 'measured torque [N m]'\n"
         << "set key top left\nset xrange [" << report::shortest(lo - pad) << ":" << report::shortest(hi + pad) << "]\n"
         << "set yrange [" << report::shortest(lo - pad) << ":" << report::shortest(hi + pad) << "]\n"
         << "plot x with lines lc rgb '#888888' dt 2 title 'y = x', " << report::gp_quote(stem + ".dat")
         << " using 1:2 with points pt 7 ps 0.3 lc rgb '#1f77b4' title 'rows'\n";
  return plot;
}

std::vector<report::OutputPlots> draw(const dynamics::ConventionReport& check, const dynamics::ResidualTable& table, const fs::path& dir,
                                      const std::string& gnuplot) {
  std::ostringstream script;
  script << report::plot_script_start(dir);
  std::vector<report::OutputPlots> all;
  const bool suggestion = check.suggested_torque.size() > 0;
  for (std::size_t j = 0; j < check.joints.size(); ++j) {
    const dynamics::JointConvention& jc = check.joints[j];
    const Eigen::Index c = static_cast<Eigen::Index>(j);
    report::OutputPlots plots{jc.name, {}, jc.findings};
    plots.plots.push_back(scatter(script, dir, "j" + std::to_string(j) + "_before", jc.name + ": " + jc.torque_column + " against the nominal torque",
                                  "Each row at (nominal, measured); on the dashed line the nominal model explains the torque as it is.",
                                  table.nominal_torque.col(c), table.torque.col(c)));
    if (suggestion) {
      plots.plots.push_back(scatter(script, dir, "j" + std::to_string(j) + "_after",
                                    jc.name + ": " + check.suggested_tau[j] + " under the suggested mapping",
                                    "The same rows with the columns, order and factors the check suggests.",
                                    check.suggested_nominal_torque.col(c), check.suggested_torque.col(c)));
    }
    all.push_back(std::move(plots));
  }
  report::run_plot_script(gnuplot, dir, script.str());
  return all;
}

// Four significant digits: a table to read, not to parse (check.json has every digit).
std::string figure(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

std::string content(const nlohmann::json& check, const std::string& log_name) {
  std::ostringstream h;
  h << "<table class=\"info\">\n<tr><th>log</th><td><code>" << report::html_escape(log_name) << "</code></td></tr>\n"
    << "<tr><th>every joint explained</th><td>" << (check.at("explained").get<bool>() ? "yes" : "no") << "</td></tr>\n";
  for (const auto& advice : check.at("advice")) h << "<tr><th>to try</th><td>" << report::html_escape(advice.get<std::string>()) << "</td></tr>\n";
  h << report::tool_row("gp-residual") << "</table>\n<table class=\"metrics\">\n<tr><th>joint</th><th>torque column</th><th>R^2 as is</th>"
    << "<th>gain</th><th>offset [N m]</th><th>fit R^2</th><th>best column</th><th>best R^2</th><th>shift [s]</th></tr>\n";
  for (const auto& j : check.at("joints")) {
    h << "<tr><th>" << report::html_escape(j.at("name").get<std::string>()) << "</th><td>" << report::html_escape(j.at("torque_column").get<std::string>())
      << "</td>";
    for (const char* key : {"r2", "gain", "offset", "fit_r2"}) h << "<td class=\"num\">" << figure(j.at(key).get<double>()) << "</td>";
    h << "<td>" << report::html_escape(j.at("best_column").get<std::string>()) << (j.at("best_sign").get<int>() < 0 ? " (sign flipped)" : "") << "</td>";
    for (const char* key : {"best_r2", "shift_s"}) h << "<td class=\"num\">" << figure(j.at(key).get<double>()) << "</td>";
    h << "</tr>\n";
  }
  h << "</table>\n";
  return h.str();
}

}  // namespace

void write_check_report(const fs::path& dir, const nlohmann::json& check, const dynamics::ConventionReport& conventions,
                        const dynamics::ResidualTable& table, const std::string& log_name, const std::string& gnuplot) {
  const report::TemporaryDirectory temporary("gp-residual");
  const std::vector<report::OutputPlots> plots = draw(conventions, table, temporary.path(), gnuplot);
  const report::PageFrame frame{.tool = "gp-residual",
                                .title = "convention check of " + fs::path(log_name).filename().string(),
                                .heading = "Convention check: the log's torques against the nominal model",
                                .figure_basis = 360,
                                .figure_max = 380,
                                .tool_css = ""};
  const std::string html = report::html_page(frame, content(check, log_name), plots, temporary.path());
  report::write_report_folder(dir, {{"check.json", check.dump(2) + "\n"}, {"report.html", html}});
}

}  // namespace gpcomp::tools
