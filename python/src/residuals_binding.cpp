// gpcomp.residuals: gp-residual's log -> residual step (dynamics/residual_log.hpp) on an array
// whose columns are named. Errors that name a row give "log:<row>" with the 0-based row index,
// and gp-residual's flags in the library's messages are written as the keywords.
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "gpcomp/bag/joint_state_log.hpp"
#include "gpcomp/options/residual_settings.hpp"
#include "gpcomp/options/setting_names.hpp"
#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/dynamics/residual_log.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/table.hpp"

namespace gpcomp::python {
namespace {

py::tuple residuals(const DoubleArray& values, const std::vector<std::string>& names, const std::string& urdf,
                    const options::ResidualSettings& settings) {
  const Eigen::Map<const RowMatrix> table = as_matrix(values, "log");
  if (static_cast<Eigen::Index>(names.size()) != table.cols()) {
    throw Error(ErrorCode::usage, "the log has " + std::to_string(table.cols()) + " columns and " +
                                      std::to_string(names.size()) + " names");
  }
  for (std::size_t j = 0; j < names.size(); ++j) {
    for (std::size_t k = 0; k < j; ++k) {
      if (names[j] == names[k]) throw Error(ErrorCode::bad_header, "log: column name '" + names[j] + "' is used twice");
    }
  }
  const dynamics::ResidualLogOptions options = options::to_residual_log_options(settings);
  const auto model = dynamics::UrdfChainModel::from_file(urdf, options::to_urdf_chain_options(settings.chain));
  dynamics::check_options(options, *model);

  // The columns build_residuals expects, in its order.
  dynamics::LogColumns log;
  log.path = "log";
  log.column_names = dynamics::required_columns(options);
  log.values.resize(table.rows(), static_cast<Eigen::Index>(log.column_names.size()));
  for (std::size_t j = 0; j < log.column_names.size(); ++j) {
    // The tools' rule: a column is found under its other spellings too (q_1, q1, a single joint's q).
    const std::optional<std::size_t> at = table::find_column(names, log.column_names[j]);
    const Eigen::Index found = at ? static_cast<Eigen::Index>(*at) : -1;
    if (found < 0) throw Error(ErrorCode::missing_column, "log: no column '" + log.column_names[j] + "'");
    log.values.col(static_cast<Eigen::Index>(j)) = table.col(found);
    for (Eigen::Index i = 0; i < table.rows(); ++i) {
      if (!std::isfinite(table(i, found))) {
        throw Error(ErrorCode::non_finite, "log:" + std::to_string(i) + ": column '" + log.column_names[j] + "' is not finite");
      }
    }
  }
  log.line_numbers.resize(static_cast<std::size_t>(table.rows()));
  for (std::size_t i = 0; i < log.line_numbers.size(); ++i) log.line_numbers[i] = i;
  dynamics::ResidualTable result;
  {
    py::gil_scoped_release release;
    result = dynamics::build_residuals(log, options, *model);
  }
  py::array_t<double> out({result.table.values.rows(), result.table.values.cols()});
  Eigen::Map<RowMatrix>(out.mutable_data(), result.table.values.rows(), result.table.values.cols()) = result.table.values;
  return py::make_tuple(result.table.column_names, std::move(out));
}

// gp-residual --bag without --urdf: the bag's JointState table.
py::tuple read_bag(const std::string& path, const options::BagSettings& settings, const std::vector<std::string>& joints) {
  const bag::JointStateLogOptions options = options::to_joint_state_log_options(settings, joints);
  bag::JointStateLog log;
  {
    py::gil_scoped_release release;
    log = bag::read_joint_state_log(path, options);
  }
  py::array_t<double> out({log.table.values.rows(), log.table.values.cols()});
  Eigen::Map<RowMatrix>(out.mutable_data(), log.table.values.rows(), log.table.values.cols()) = log.table.values;
  return py::make_tuple(log.table.column_names, std::move(out), log.start_ns, log.other_joints);
}

}  // namespace

void bind_residuals(py::module_& m) {
  m.def(
      "_read_bag",
      [](const std::string& path, const std::vector<std::string>& topic, const std::string& time_source,
         const std::vector<std::string>& joints) {
        options::BagSettings settings;
        settings.topic = topic;
        settings.time_source = time_source;
        try {
          return read_bag(path, settings, joints);
        } catch (const Error& e) {
          throw Error(e.code(), gpcomp::options::with_setting_names(e.what(), [](const std::string& setting) { return setting; }));
        }
      },
      py::arg("path"), py::arg("topic"), py::arg("time_source"), py::arg("joints"));
  m.def(
      "_residuals",
      [](const DoubleArray& values, const std::vector<std::string>& names, const std::string& urdf,
         const options::ResidualSettings& settings) {
        try {
          return residuals(values, names, urdf, settings);
        } catch (const Error& e) {
          throw Error(e.code(), gpcomp::options::with_setting_names(e.what(), [](const std::string& setting) { return setting; }));
        }
      },
      py::arg("values"), py::arg("names"), py::arg("urdf"), py::arg("settings"));

  // gp-residual's settings (gpcomp/options/residual_settings.hpp), field by field.
  using Settings = options::ResidualSettings;
  py::class_<options::ChainSettings>(m, "_ChainSettings")
      .def(py::init<>())
      .def_readwrite("base", &options::ChainSettings::base)
      .def_readwrite("tip", &options::ChainSettings::tip)
      .def_readwrite("gravity", &options::ChainSettings::gravity);
  py::class_<Settings>(m, "_ResidualSettings")
      .def(py::init<>())
      .def_readwrite("q", &Settings::q)
      .def_readwrite("dq", &Settings::dq)
      .def_readwrite("ddq", &Settings::ddq)
      .def_readwrite("tau", &Settings::tau)
      .def_readwrite("time", &Settings::time)
      .def_readwrite("dt", &Settings::dt)
      .def_readwrite("run", &Settings::run)
      .def_readwrite("differentiate", &Settings::differentiate)
      .def_readwrite("lowpass", &Settings::lowpass)
      .def_readwrite("max_gap", &Settings::max_gap)
      .def_readwrite("trim", &Settings::trim)
      .def_readwrite("features", &Settings::features)
      .def_readwrite("chain", &Settings::chain);
}

}  // namespace gpcomp::python
