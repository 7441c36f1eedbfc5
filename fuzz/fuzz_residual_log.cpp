// gp-residual's log reader: a CSV log through parse_csv_columns and build_residuals against a
// two-joint URDF chain, as the tool runs them. The first two bytes choose the options (time column
// or a fixed step, run column, logged or differentiated dq and ddq, the differentiation, the
// low-pass, the trim); the rest is the log. A table that comes out must have finite values, the
// right shape, and a time that increases inside each run.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_support.hpp"
#include "gpcomp/dynamics/differentiation.hpp"
#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/dynamics/residual_log.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/csv.hpp"

namespace {

namespace dyn = gpcomp::dynamics;

// Two links of 1 kg and 0.5 m turning about y, with a fixed tool link.
constexpr const char* kUrdf = R"(<robot name="two">
  <link name="base"/>
  <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/></joint>
  <link name="l1"><inertial><origin xyz="0.25 0 0"/><mass value="1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <link name="l2"><inertial><origin xyz="0.25 0 0"/><mass value="1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="tool" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
  <link name="tip"/>
</robot>)";

const dyn::UrdfChainModel& model() {
  static const std::unique_ptr<dyn::UrdfChainModel> chain = dyn::UrdfChainModel::from_string(kUrdf);
  return *chain;
}

dyn::ResidualLogOptions options_from(std::uint8_t a, std::uint8_t b) {
  dyn::ResidualLogOptions o;
  o.q = {"q1", "q2"};
  o.tau = {"tau1", "tau2"};
  // Copies of named strings: assigning the literals trips GCC 12's false -Wrestrict (bug 105329).
  static const std::string kTime = "t", kRun = "run";
  if (a & 1) o.time = kTime; else o.dt = 0.01;
  if (a & 2) o.run = kRun;
  if (a & 4) o.dq = {"dq1", "dq2"};
  if (a & 8) o.ddq = {"ddq1", "ddq2"};
  static const char* const kMethods[] = {"central", "savgol:5:2", "savgol:7:3", "savgol:9:4"};
  o.differentiation = dyn::DifferentiationMethod::parse(kMethods[(a >> 4) & 3]);
  if (a & 64) o.lowpass_hz = 1.0 + (b & 15);
  o.trim = (b >> 4) & 3;
  o.max_gap = (b & 128) ? 1.5 : 4.0;
  if (a & 128) o.features = {dyn::Feature::q, dyn::Feature::dq};
  return o;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const dyn::ResidualLogOptions options = options_from(data[0], data[1]);
  const std::string_view text(reinterpret_cast<const char*>(data) + 2, size - 2);
  try {
    gpcomp::table::CsvColumns csv = gpcomp::table::parse_csv_columns(text, "log.csv", dyn::required_columns(options));
    const dyn::LogColumns log = std::move(csv);
    const dyn::ResidualTable result = dyn::build_residuals(log, options, model());
    const gpcomp::table::Table& table = result.table;
    const Eigen::Index features = static_cast<Eigen::Index>(options.features.size());
    const Eigen::Index columns = 1 + 2 * features + 2 + (result.runs > 1 ? 1 : 0);
    if (table.values.cols() != columns || static_cast<std::size_t>(table.values.cols()) != table.column_names.size()) {
      gpcomp::fuzz::finding("residual table of the wrong width");
    }
    if (table.values.rows() != log.values.rows() - 2 * options.trim * result.runs) {
      gpcomp::fuzz::finding("residual table of the wrong length");
    }
    if (!table.values.allFinite()) gpcomp::fuzz::finding("residual table not finite");
    const Eigen::Index run_column = result.runs > 1 ? columns - 1 : -1;
    for (Eigen::Index r = 1; r < table.values.rows(); ++r) {
      const bool same_run = run_column < 0 || table.values(r, run_column) == table.values(r - 1, run_column);
      if (same_run && !(table.values(r, 0) > table.values(r - 1, 0))) gpcomp::fuzz::finding("time not increasing in a run");
    }
  } catch (const gpcomp::Error&) {
  }
  return 0;
}
