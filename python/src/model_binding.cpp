// gpcomp.Model (a frozen model: load, save, pickle) and gpcomp.Predictor (batch prediction).
//
// Predictor.predict runs the rows through gpcomp::runtime::Predictor::predict_batch (blocks of rows,
// one triangular solve each, on the predictor's threads), with the GIL released; the rows are read from the
// caller's C-contiguous float64 array and the results written into the returned arrays. A mutex makes one
// Python Predictor safe to share between Python threads (calls then take turns).
#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <system_error>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/model_io.hpp"
#include "gpcomp/runtime/predictor.hpp"
#include "gpcomp/train/threads.hpp"

namespace gpcomp::python {
using runtime::Model;
using runtime::ModelEncoding;
using runtime::OutputModel;
using runtime::PredictStatus;
using runtime::Predictor;
using runtime::VarianceKind;
using runtime::load_model;
using runtime::method_name;
using runtime::model_from_bytes;
using runtime::model_to_bytes;
using runtime::predict_status_message;
using runtime::save_model;
using runtime::variance_kind_from_name;
using runtime::variance_kind_name;

namespace {

py::bytes model_bytes(const Model& model, ModelEncoding encoding) { return py::bytes(model_to_bytes(model, encoding)); }

class BatchPredictor {
 public:
  BatchPredictor(std::shared_ptr<const Model> model, VarianceKind kind, int threads)
      : model_(std::move(model)), kind_(kind), predictor_(model_, kind_) {
    const int cores = train::resolve_threads(0);
    if (threads < 0 || threads > 4 * cores) {
      throw Error(ErrorCode::usage, "threads must be 0 (all cores) to " + std::to_string(4 * cores) + ", got " + std::to_string(threads));
    }
    threads_ = train::resolve_threads(threads);
  }

  const Model& model() const { return *model_; }
  VarianceKind kind() const { return kind_; }
  int threads() const { return threads_; }

  py::object predict(const DoubleArray& inputs, bool return_std) {
    const Eigen::Map<const RowMatrix> x = as_matrix(inputs, "X");
    const auto d = static_cast<Eigen::Index>(model_->input_dim());
    const auto m = static_cast<Eigen::Index>(model_->output_dim());
    if (x.cols() != d) {
      throw Error(ErrorCode::usage, "X has " + std::to_string(x.cols()) + " columns; the model takes " + std::to_string(d) +
                                        " inputs (" + join(model_->input_names) + ")");
    }
    if (return_std && !model_->has_variance()) {
      throw Error(ErrorCode::usage, "return_std: the model was saved without its Cholesky factors (keep_variance=False, "
                                    "gp-fit --no-variance), so it predicts means only");
    }
    const Eigen::Index rows = x.rows();
    py::array_t<double> mean({rows, m});
    py::array_t<double> std_dev = return_std ? py::array_t<double>({rows, m}) : py::array_t<double>();
    PredictStatus status = PredictStatus::ok;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      double* variances = return_std ? std_dev.mutable_data() : nullptr;
      status = predictor_.predict_batch(x.data(), rows, mean.mutable_data(), variances, threads_);
      if (status == PredictStatus::ok && return_std) {
        for (Eigen::Index i = 0; i < rows * m; ++i) variances[i] = std::sqrt(variances[i]);
      }
    }
    if (status == PredictStatus::out_of_memory) throw std::bad_alloc();
    if (status == PredictStatus::non_finite_input) {  // which row: looked for only when one is bad
      Eigen::Index row = 0;
      while (row < rows && x.row(row).allFinite()) ++row;
      throw Error(ErrorCode::non_finite, "X row " + std::to_string(row) + ": " + predict_status_message(status));
    }
    if (status != PredictStatus::ok) throw Error(ErrorCode::usage, std::string("X: ") + predict_status_message(status));
    if (!return_std) return mean;
    return py::make_tuple(std::move(mean), std::move(std_dev));
  }

 private:
  static std::string join(const std::vector<std::string>& names) {
    std::string text;
    for (const std::string& n : names) text.append(text.empty() ? "" : ", ").append(n);
    return text;
  }

  std::shared_ptr<const Model> model_;
  VarianceKind kind_;
  Predictor predictor_;
  int threads_ = 1;
  std::mutex mutex_;
};

VarianceKind kind_from_name(const std::string& name) {
  const std::optional<VarianceKind> kind = variance_kind_from_name(name);
  if (!kind) throw Error(ErrorCode::usage, "kind must be 'latent' (the GP's f) or 'observation' (f + noise), got '" + name + "'");
  return *kind;
}

}  // namespace

void bind_models(py::module_& m) {
  py::class_<PyModel>(m, "Model")
      .def_property_readonly("report", [](const PyModel& self) { return self.report; })
      .def_property_readonly("input_names", [](const PyModel& self) { return self.model->input_names; })
      .def_property_readonly("output_names",
                             [](const PyModel& self) {
                               std::vector<std::string> names;
                               for (const OutputModel& o : self.model->outputs) names.push_back(o.name);
                               return names;
                             })
      .def_property_readonly("method", [](const PyModel& self) { return std::string(method_name(self.model->method)); })
      .def_property_readonly("kernels",
                             [](const PyModel& self) {
                               std::vector<std::string> specs;
                               for (const OutputModel& o : self.model->outputs) specs.push_back(o.kernel.spec());
                               return specs;
                             })
      .def_property_readonly("has_variance", [](const PyModel& self) { return self.model->has_variance(); })
      .def("to_dict", [](const PyModel& self) {
        return py::module_::import("json").attr("loads")(model_bytes(*self.model, ModelEncoding::json));
      })
      .def("save", [](const PyModel& self, const std::string& path) { save_model(*self.model, path); }, py::arg("path"))
      .def("to_bytes", [](const PyModel& self, const std::string& encoding) {
        if (encoding != "json" && encoding != "cbor") throw Error(ErrorCode::usage, "encoding must be 'json' or 'cbor', got '" + encoding + "'");
        return model_bytes(*self.model, encoding == "cbor" ? ModelEncoding::cbor : ModelEncoding::json);
      }, py::arg("encoding") = "cbor")
      .def(py::pickle(
          [](const PyModel& self) { return py::make_tuple(model_bytes(*self.model, ModelEncoding::cbor), self.report); },
          [](const py::tuple& state) {
            if (state.size() != 2) throw Error(ErrorCode::bad_model, "pickled gpcomp.Model: expected (bytes, report)");
            const std::string bytes = state[0].cast<std::string>();
            const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
            PyModel model;
            model.model = std::make_shared<const Model>(model_from_bytes({data, bytes.size()}, ModelEncoding::cbor, "pickled gpcomp.Model"));
            model.report = state[1];
            return model;
          }));

  m.def("_load_model", [](const std::string& path) {
    PyModel model;
    model.model = load_model(path);
    return model;
  }, py::arg("path"));
  m.def("_model_from_bytes", [](const py::bytes& data, const std::string& encoding) {
    if (encoding != "json" && encoding != "cbor") throw Error(ErrorCode::usage, "encoding must be 'json' or 'cbor', got '" + encoding + "'");
    const std::string bytes = data;
    PyModel model;
    model.model = std::make_shared<const Model>(model_from_bytes({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()},
                                                                 encoding == "cbor" ? ModelEncoding::cbor : ModelEncoding::json, "bytes"));
    return model;
  }, py::arg("data"), py::arg("encoding") = "cbor");

  py::class_<BatchPredictor>(m, "Predictor")
      .def(py::init([](const PyModel& model, const std::string& kind, int threads) {
             return std::make_unique<BatchPredictor>(model.model, kind_from_name(kind), threads);
           }),
           py::arg("model"), py::arg("kind") = "latent", py::arg("threads") = 0)
      .def_property_readonly("kind", [](const BatchPredictor& self) { return std::string(variance_kind_name(self.kind())); })
      .def_property_readonly("threads", &BatchPredictor::threads)
      .def_property_readonly("input_dim", [](const BatchPredictor& self) { return self.model().input_dim(); })
      .def_property_readonly("output_dim", [](const BatchPredictor& self) { return self.model().output_dim(); })
      .def("predict", &BatchPredictor::predict, py::arg("X"), py::arg("return_std") = false);
}

}  // namespace gpcomp::python
