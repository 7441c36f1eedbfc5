// What the binding files of gpcomp's Python module (_core) share: numpy <-> Eigen without
// surprises, JSON -> Python objects, and the messages' option names in Python's spelling.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "gpcomp/runtime/model.hpp"

namespace gpcomp::python {

namespace py = pybind11;

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
// A C-contiguous float64 array: numpy hands it over without a copy when it already is one
// (forcecast converts other dtypes and layouts, copying only then).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// What gpcomp.Model holds: the frozen model, and the fit report when fitted in this process.
struct PyModel {
  std::shared_ptr<const runtime::Model> model;
  py::object report = py::none();
};

// A 2-D array as a row-major view (no copy), or a usage error naming `what` and its shape.
Eigen::Map<const RowMatrix> as_matrix(const DoubleArray& array, const char* what);
// A 1-D array as n x 1, a 2-D one as itself.
Eigen::Map<const RowMatrix> as_columns(const DoubleArray& array, const char* what);

// nlohmann::json -> dict / list / str / float / int / bool / None (NaN was already null).
py::object to_python(const nlohmann::json& value);


void bind_models(py::module_& m);     // Model, Predictor, load_model
void bind_fit(py::module_& m);        // fit, fit_defaults, cross_validate
void bind_metrics(py::module_& m);    // metrics
void bind_residuals(py::module_& m);  // residuals
void bind_local(py::module_& m);      // LocalGp

}  // namespace gpcomp::python
