// gpcomp._core: the C++ engine for the Python package (python/gpcomp). gpcomp::Error becomes the
// exception class of its code, from gpcomp.errors (one class per gpcomp::ErrorCode).
#include <algorithm>
#include <cctype>
#include <exception>
#include <utility>

#include "bindings.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/version.hpp"

namespace gpcomp::python {

Eigen::Map<const RowMatrix> as_matrix(const DoubleArray& array, const char* what) {
  if (array.ndim() != 2) {
    throw Error(ErrorCode::usage, std::string(what) + " must be a 2-D array (rows x columns), got " +
                                      std::to_string(array.ndim()) + " dimension(s)");
  }
  return {array.data(), static_cast<Eigen::Index>(array.shape(0)), static_cast<Eigen::Index>(array.shape(1))};
}

Eigen::Map<const RowMatrix> as_columns(const DoubleArray& array, const char* what) {
  if (array.ndim() == 1) return {array.data(), static_cast<Eigen::Index>(array.shape(0)), 1};
  return as_matrix(array, what);
}

py::object to_python(const nlohmann::json& value) {
  // The json module reads what nlohmann writes; through text is simple and this is no hot path.
  return py::module_::import("json").attr("loads")(value.dump());
}

}  // namespace gpcomp::python

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  m.doc() = "gpcomp's C++ engine; use the gpcomp package, which wraps it.";
  m.attr("__version__") = gpcomp::version();
  // The classes live in Python (gpcomp/errors.py): they subclass ValueError, OSError, ... as fits.
  py::module_::import("gpcomp.errors");
  py::register_exception_translator([](std::exception_ptr pointer) {
    try {
      if (pointer) std::rethrow_exception(pointer);
    } catch (const gpcomp::Error& e) {
      py::object cls = py::module_::import("gpcomp.errors").attr("class_for_code")(static_cast<int>(e.code()));
      PyErr_SetString(cls.ptr(), e.what());
    }
  });
  // Every error code with its name, so that gpcomp.errors can be checked against the enum.
  py::dict codes;
  for (int code = 0; code < 256; ++code) {
    const char* name = gpcomp::error_code_name(static_cast<gpcomp::ErrorCode>(code));
    if (std::string(name) != "unknown") codes[py::int_(code)] = name;
  }
  m.attr("error_codes") = codes;
  gpcomp::python::bind_models(m);
  gpcomp::python::bind_fit(m);
  gpcomp::python::bind_metrics(m);
  gpcomp::python::bind_residuals(m);
  gpcomp::python::bind_local(m);
}
