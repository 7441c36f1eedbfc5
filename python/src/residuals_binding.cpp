// gpcomp.residuals: gp-residual's log -> residual step (dynamics/residual_log.hpp) on an array
// whose columns are named. Errors that name a row give "log:<row>" with the 0-based row index,
// and gp-residual's flags in the library's messages are written as the keywords.
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "gpcomp/options/setting_names.hpp"
#include "gpcomp/dynamics/nominal_model.hpp"
#include "gpcomp/dynamics/residual_log.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/table.hpp"

namespace gpcomp::python {
namespace {

py::tuple residuals(const DoubleArray& values, const std::vector<std::string>& names, const std::string& urdf,
                    dynamics::ResidualLogOptions options, const std::string& differentiate, const std::string& features,
                    const std::string& base, const std::string& tip, const std::vector<double>& gravity) {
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
  if (gravity.size() != 3) throw Error(ErrorCode::usage, "gravity must have 3 entries");
  dynamics::UrdfChainOptions chain;
  chain.base = base;
  chain.tip = tip;
  chain.gravity = Eigen::Vector3d(gravity[0], gravity[1], gravity[2]);
  const auto model = dynamics::UrdfChainModel::from_file(urdf, chain);
  options.differentiation = dynamics::DifferentiationMethod::parse(differentiate);
  options.features = dynamics::parse_features(features);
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

}  // namespace

void bind_residuals(py::module_& m) {
  m.def(
      "_residuals",
      [](const DoubleArray& values, const std::vector<std::string>& names, const std::string& urdf,
         const dynamics::ResidualLogOptions& options, const std::string& differentiate, const std::string& features,
         const std::string& base, const std::string& tip, const std::vector<double>& gravity) {
        try {
          return residuals(values, names, urdf, options, differentiate, features, base, tip, gravity);
        } catch (const Error& e) {
          throw Error(e.code(), gpcomp::options::with_setting_names(e.what(), [](const std::string& setting) { return setting; }));
        }
      },
      py::arg("values"), py::arg("names"), py::arg("urdf"), py::arg("options"), py::arg("differentiate"),
      py::arg("features"), py::arg("base"), py::arg("tip"), py::arg("gravity"));

  py::class_<dynamics::ResidualLogOptions>(m, "_ResidualLogOptions")
      .def(py::init<>())
      .def_readwrite("q", &dynamics::ResidualLogOptions::q)
      .def_readwrite("dq", &dynamics::ResidualLogOptions::dq)
      .def_readwrite("ddq", &dynamics::ResidualLogOptions::ddq)
      .def_readwrite("tau", &dynamics::ResidualLogOptions::tau)
      .def_readwrite("time", &dynamics::ResidualLogOptions::time)
      .def_readwrite("dt", &dynamics::ResidualLogOptions::dt)
      .def_readwrite("run", &dynamics::ResidualLogOptions::run)
      .def_readwrite("lowpass_hz", &dynamics::ResidualLogOptions::lowpass_hz)
      .def_readwrite("max_gap", &dynamics::ResidualLogOptions::max_gap)
      .def_readwrite("trim", &dynamics::ResidualLogOptions::trim);
}

}  // namespace gpcomp::python
