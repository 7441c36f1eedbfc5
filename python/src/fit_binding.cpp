// gpcomp.fit and gpcomp.cross_validate: gp-fit's and gp-cv's work on arrays. The options arrive
// as a dict keyed by the settings' names (gpcomp/options/fit_settings.hpp; priors for prior) and
// fill the same FitSettings the tools' flags fill, so that defaults, parsing and checks have one
// definition.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "gpcomp/options/fit_settings.hpp"
#include "gpcomp/options/series_settings.hpp"
#include "gpcomp/options/setting_names.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/version.hpp"
#include "gpcomp/train/cross_validation.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/fit.hpp"
#include "gpcomp/train/fit_report.hpp"
#include "gpcomp/train/series_fit.hpp"
#include "gpcomp/train/threads.hpp"

namespace gpcomp::python {
using runtime::Model;

namespace {

using Settings = gpcomp::options::FitSettings;

// One entry per fit setting: its keyword, how to read it into Settings, and how to show the default.
struct SettingField {
  const char* keyword;
  std::function<void(Settings&, const py::handle&)> set;
  std::function<py::object(const Settings&)> get;
};

template <typename T>
SettingField field(const char* keyword, T Settings::*member) {
  return {keyword, [member](Settings& f, const py::handle& value) { f.*member = value.cast<T>(); },
          [member](const Settings& f) { return py::cast(f.*member); }};
}

// A field of the chain (FitSettings::chain).
template <typename T>
SettingField chain_field(const char* keyword, T gpcomp::options::ChainSettings::*member) {
  return {keyword, [member](Settings& f, const py::handle& value) { f.chain.*member = value.cast<T>(); },
          [member](const Settings& f) { return py::cast(f.chain.*member); }};
}

const std::vector<SettingField>& setting_fields() {
  static const std::vector<SettingField> fields = {
      field("objective", &Settings::objective),     field("noise", &Settings::noise),
      field("method", &Settings::method),
      field("inducing", &Settings::inducing),       field("inducing_init", &Settings::inducing_init),
      field("subset", &Settings::subset),           field("optimize_inducing", &Settings::optimize_inducing),
      field("block_rows", &Settings::block_rows),   field("optimizer", &Settings::optimizer),
      field("restarts", &Settings::restarts),       field("seed", &Settings::seed),
      field("max_iters", &Settings::max_iters),     field("bounds", &Settings::bounds),
      field("priors", &Settings::prior),            field("init", &Settings::init),
      field("basis", &Settings::basis),             field("basis_prior", &Settings::basis_prior),
      field("urdf", &Settings::urdf),               chain_field("base", &gpcomp::options::ChainSettings::base),
      chain_field("tip", &gpcomp::options::ChainSettings::tip), chain_field("gravity", &gpcomp::options::ChainSettings::gravity),
      field("coulomb_velocity", &Settings::coulomb_velocity), field("torque_offset", &Settings::torque_offset),
      field("basis_inputs", &Settings::basis_inputs),
      field("basis_share", &Settings::basis_share),
  };
  return fields;
}

// A message with the library's field names in the keywords' spelling.
std::string keyword_names(const std::string& message) {
  return gpcomp::options::with_setting_names(message, [](const std::string& setting) { return setting == "prior" ? std::string("priors") : setting; });
}

Settings settings_from(const py::dict& options, Settings settings) {
  for (const auto& [key, value] : options) {
    const std::string name = key.cast<std::string>();
    const SettingField* found = nullptr;
    for (const SettingField& f : setting_fields()) found = name == f.keyword ? &f : found;
    if (found == nullptr) throw Error(ErrorCode::usage, "unknown fit option '" + name + "'");
    try {
      found->set(settings, value);
    } catch (const py::cast_error&) {
      throw Error(ErrorCode::usage, name + ": " + py::str(py::repr(value)).cast<std::string>() +
                                        " is not of the default's type, or out of its range (default: " +
                                        py::str(py::repr(found->get(Settings{}))).cast<std::string>() + ")");
    }
  }
  // fit_gp checks the counts, to_fit_options the rest.
  return settings;
}

// Runs `work`, naming options as the Python keywords do in any error leaving it.
template <typename Work>
auto with_keywords(Work&& work) {
  try {
    return work();
  } catch (const Error& e) {
    throw Error(e.code(), keyword_names(e.what()));
  }
}

train::Dataset dataset_from(const DoubleArray& x, const DoubleArray& y, std::vector<std::string> input_names,
                            std::vector<std::string> output_names) {
  const Eigen::Map<const RowMatrix> inputs = as_matrix(x, "X");
  const Eigen::Map<const RowMatrix> outputs = as_columns(y, "y");
  if (inputs.rows() != outputs.rows()) {  // make_dataset would say "inputs" and "outputs"
    throw Error(ErrorCode::usage, "X has " + std::to_string(inputs.rows()) + " rows and y " + std::to_string(outputs.rows()));
  }
  return train::make_dataset(inputs, outputs, std::move(input_names), std::move(output_names));
}

py::dict defaults(const Settings& settings) {
  py::dict d;
  for (const SettingField& f : setting_fields()) d[f.keyword] = f.get(settings);
  return d;
}

// One value per row of `data` from an optional 1-D array (`what` names it in errors).
Eigen::VectorXd per_row(const std::optional<DoubleArray>& values, const train::Dataset& data, const char* what) {
  if (!values) return {};
  const Eigen::Map<const RowMatrix> column = as_columns(*values, what);
  if (column.cols() != 1 || column.rows() != data.rows()) {
    throw Error(ErrorCode::usage, std::string(what) + " must hold one value per row of X");
  }
  return column.col(0);
}

PyModel fit(const DoubleArray& x, const DoubleArray& y, std::vector<std::string> input_names,
            std::vector<std::string> output_names, const std::string& kernel, int threads, bool keep_variance,
            const py::dict& options, const std::optional<DoubleArray>& time, const std::optional<DoubleArray>& run,
            const std::string& thin, const std::string& select, const std::string& call) {
  return with_keywords([&] {
    const Settings settings = settings_from(options, Settings{});
    train::FitOptions fit_options = gpcomp::options::to_fit_options(settings);
    fit_options.kernel = kernel;
    fit_options.threads = threads;
    fit_options.keep_variance = keep_variance;
    gpcomp::options::SeriesSettings series_settings;
    series_settings.thin = thin;
    series_settings.select = select;
    const train::SeriesFitOptions series = gpcomp::options::to_series_fit_options(series_settings);
    train::Dataset data = dataset_from(x, y, std::move(input_names), std::move(output_names));
    data.time = per_row(time, data, "time");
    data.run_labels = per_row(run, data, "run");
    if (data.run_labels.size() > 0 && data.time.size() == 0) throw Error(ErrorCode::usage, "run labels need the rows' time");
    train::SeriesFitResult fitted;
    {
      py::gil_scoped_release release;
      fitted = train::fit_series(data, fit_options, series);
    }
    train::FitResult& result = fitted.fit;
    nlohmann::json report = train::series_report_to_json(fitted, fit_options);
    Model model = std::move(result.model);
    model.provenance.tool = std::string("gpcomp-python ") + version();
    model.provenance.command_line = call;
    report["tool"] = "gpcomp-python";
    report["version"] = version();
    report["threads"] = train::resolve_threads(threads);
    for (auto& w : report["warnings"]) w = keyword_names(w.get<std::string>());
    PyModel out;
    out.model = std::make_shared<const Model>(std::move(model));
    out.report = to_python(report);
    return out;
  });
}

py::dict cross_validate(const DoubleArray& x, const DoubleArray& y, std::vector<std::string> input_names,
                        std::vector<std::string> output_names, const std::vector<std::string>& kernels, int folds,
                        const std::string& scheme, const std::optional<DoubleArray>& groups, bool loo, int threads,
                        const py::dict& options) {
  return with_keywords([&] {
    const train::FitOptions base = gpcomp::options::to_fit_options(settings_from(options, gpcomp::options::CvSettings{}.fit));
    const train::Dataset data = dataset_from(x, y, std::move(input_names), std::move(output_names));
    const train::FoldScheme fold_scheme = train::fold_scheme_from_name(scheme);
    std::vector<train::Fold> fold_list;
    if (groups) {
      if (fold_scheme != train::FoldScheme::blocked) throw Error(ErrorCode::usage, "groups makes folds of whole runs; it takes no scheme='random'");
      const Eigen::Map<const RowMatrix> labels = as_columns(*groups, "groups");
      if (labels.cols() != 1 || labels.rows() != data.rows()) throw Error(ErrorCode::usage, "groups must hold one label per row of X");
      fold_list = train::make_run_folds(labels.col(0), folds);
    } else {
      fold_list = train::make_folds(data.rows(), folds, fold_scheme, base.seed);
    }
    train::CrossValidationOptions cv_options;
    cv_options.threads = threads;
    cv_options.with_loo = loo;
    train::CrossValidationResult cv;
    {
      py::gil_scoped_release release;
      cv = train::cross_validate(data, kernels, base, fold_list, cv_options);
    }
    nlohmann::json ranked = train::cross_validation_to_json(cv);
    ranked["rows"] = data.rows();
    ranked["inputs"] = data.input_names;
    ranked["outputs"] = data.output_names;
    ranked["folds"] = folds;
    ranked["scheme"] = scheme;
    ranked["threads"] = train::resolve_threads(threads);
    py::dict result = to_python(ranked);
    PyModel best;
    best.model = std::make_shared<const Model>(cv.kernels[static_cast<std::size_t>(cv.best)].model);
    result["best_model"] = py::cast(std::move(best));
    return result;
  });
}

}  // namespace

void bind_fit(py::module_& m) {
  m.def("fit_defaults", [] {
    py::dict d = defaults(Settings{});
    const gpcomp::options::SeriesSettings series;
    d["thin"] = series.thin;
    d["select"] = series.select;
    return d;
  }, "gp-fit's defaults, by keyword");
  m.def("cv_defaults", [] {
    const gpcomp::options::CvSettings cv;
    py::dict d = defaults(cv.fit);
    d["kernels"] = train::split_kernel_list(cv.kernels);
    d["folds"] = cv.folds;
    d["scheme"] = cv.scheme;
    return d;
  }, "gp-cv's defaults, by keyword");
  m.def("_fit", &fit, py::arg("X"), py::arg("y"), py::arg("input_names"), py::arg("output_names"), py::arg("kernel"),
        py::arg("threads"), py::arg("keep_variance"), py::arg("options"), py::arg("time"), py::arg("run"), py::arg("thin"),
        py::arg("select"), py::arg("call"));
  m.def("_cross_validate", &cross_validate, py::arg("X"), py::arg("y"), py::arg("input_names"), py::arg("output_names"),
        py::arg("kernels"), py::arg("folds"), py::arg("scheme"), py::arg("groups"), py::arg("loo"), py::arg("threads"),
        py::arg("options"));
}

}  // namespace gpcomp::python
