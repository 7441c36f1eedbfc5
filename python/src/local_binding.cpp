// gpcomp.LocalGp: the runtime's local GP experts (gpcomp::runtime::LocalGp) for logs replayed in
// Python: add the rows of a log in order, predict where a controller would ask. Each call takes
// the rows of a C-contiguous float64 array and runs them through add() or predict() one by one
// with the GIL released; a mutex makes one object safe to share between Python threads (calls
// then take turns).
#include <cmath>
#include <memory>
#include <mutex>
#include <string>

#include "bindings.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/runtime/local_gp.hpp"

namespace gpcomp::python {
using runtime::AddResult;
using runtime::AddTrigger;
using runtime::LocalGp;
using runtime::LocalOptions;
using runtime::PredictStatus;

namespace {

AddTrigger::Kind trigger_from_name(const std::string& name) {
  if (name == "always") return AddTrigger::Kind::always;
  if (name == "error") return AddTrigger::Kind::error;
  if (name == "variance") return AddTrigger::Kind::variance;
  if (name == "error_or_variance") return AddTrigger::Kind::error_or_variance;
  throw Error(ErrorCode::usage, "trigger must be 'always', 'error', 'variance' or 'error_or_variance', got '" + name + "'");
}

class PyLocalGp {
 public:
  PyLocalGp(std::shared_ptr<const runtime::Model> model, const LocalOptions& options) : local_(std::move(model), options) {}

  // Adds the rows of X, Y in order; the count of each result.
  py::dict add(const DoubleArray& inputs, const DoubleArray& targets) {
    const Eigen::Map<const RowMatrix> x = as_matrix(inputs, "X"), y = as_columns(targets, "y");
    check_columns(x, y);
    std::uint64_t counts[4] = {0, 0, 0, 0};
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      for (Eigen::Index i = 0; i < x.rows(); ++i) ++counts[static_cast<int>(local_.add(x.row(i).data(), y.row(i).data()))];
    }
    py::dict result;
    result["added"] = counts[0];
    result["skipped"] = counts[1];
    result["rejected"] = counts[2];
    result["bad_input"] = counts[3];
    return result;
  }

  py::object predict(const DoubleArray& inputs, bool return_std) {
    const Eigen::Map<const RowMatrix> x = as_matrix(inputs, "X");
    const Eigen::Index m = local_.output_dim();
    if (x.cols() != local_.input_dim()) {
      throw Error(ErrorCode::usage, "X has " + std::to_string(x.cols()) + " columns; the model takes " +
                                        std::to_string(local_.input_dim()) + " inputs");
    }
    py::array_t<double> mean({x.rows(), m}), std_dev({x.rows(), m});
    Eigen::Index bad = -1;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      double* means = mean.mutable_data();
      double* variances = std_dev.mutable_data();
      for (Eigen::Index i = 0; i < x.rows() && bad < 0; ++i) {
        if (local_.predict(x.row(i).data(), means + i * m, variances + i * m) != PredictStatus::ok) bad = i;
      }
      for (Eigen::Index i = 0; i < x.rows() * m; ++i) variances[i] = std::sqrt(variances[i]);
    }
    if (bad >= 0) throw Error(ErrorCode::non_finite, "X row " + std::to_string(bad) + ": a non-finite input");
    if (!return_std) return mean;
    return py::make_tuple(std::move(mean), std::move(std_dev));
  }

  py::dict counts() {
    std::lock_guard<std::mutex> lock(mutex_);
    py::dict c;
    c["added"] = local_.added();
    c["skipped"] = local_.skipped();
    c["rejected"] = local_.rejected();
    c["dropped"] = local_.dropped();
    c["splits"] = local_.splits();
    return c;
  }

  // A value read under the lock, so that it does not race with an add or predict of another thread.
  template <class Read>
  auto read(Read&& value) {
    std::lock_guard<std::mutex> lock(mutex_);
    return value(local_);
  }

 private:
  void check_columns(const Eigen::Map<const RowMatrix>& x, const Eigen::Map<const RowMatrix>& y) const {
    if (x.cols() != local_.input_dim() || y.cols() != local_.output_dim() || x.rows() != y.rows()) {
      throw Error(ErrorCode::usage, "X and y must have the same rows and the model's " + std::to_string(local_.input_dim()) +
                                        " inputs and " + std::to_string(local_.output_dim()) + " outputs, got X " +
                                        std::to_string(x.rows()) + " x " + std::to_string(x.cols()) + " and y " +
                                        std::to_string(y.rows()) + " x " + std::to_string(y.cols()));
    }
  }

  LocalGp local_;
  std::mutex mutex_;
};

}  // namespace

void bind_local(py::module_& m) {
  const LocalOptions defaults;
  py::class_<PyLocalGp>(m, "LocalGp")
      .def(py::init([](const PyModel& model, Eigen::Index expert_size, Eigen::Index max_points, Eigen::Index max_experts,
                       double overlap, Eigen::Index blend, bool precision_weights, const std::string& trigger, double kappa,
                       double variance_ratio, const std::string& kind) {
             LocalOptions o;
             o.expert_size = expert_size;
             o.max_points = max_points;
             o.max_experts = max_experts;
             o.overlap = overlap;
             o.blend = blend;
             o.precision_weights = precision_weights;
             o.trigger.kind = trigger_from_name(trigger);
             o.trigger.kappa = kappa;
             o.trigger.variance_ratio = variance_ratio;
             const std::optional<runtime::VarianceKind> variance = runtime::variance_kind_from_name(kind);
             if (!variance) throw Error(ErrorCode::usage, "kind must be 'latent' or 'observation', got '" + kind + "'");
             o.variance = *variance;
             return std::make_unique<PyLocalGp>(model.model, o);
           }),
           // The defaults are LocalOptions' own.
           py::arg("model"), py::kw_only(), py::arg("expert_size") = defaults.expert_size,
           py::arg("max_points") = defaults.max_points, py::arg("max_experts") = defaults.max_experts,
           py::arg("overlap") = defaults.overlap, py::arg("blend") = defaults.blend,
           py::arg("precision_weights") = defaults.precision_weights, py::arg("trigger") = "always",
           py::arg("kappa") = defaults.trigger.kappa, py::arg("variance_ratio") = defaults.trigger.variance_ratio,
           py::arg("kind") = "latent")
      .def("add", &PyLocalGp::add, py::arg("X"), py::arg("y"))
      .def("predict", &PyLocalGp::predict, py::arg("X"), py::arg("return_std") = false)
      .def_property_readonly("counts", &PyLocalGp::counts)
      .def_property_readonly("size", [](PyLocalGp& self) { return self.read([](const LocalGp& l) { return l.size(); }); })
      .def_property_readonly("experts", [](PyLocalGp& self) { return self.read([](const LocalGp& l) { return l.experts(); }); })
      .def_property_readonly("pool_bytes", [](PyLocalGp& self) { return self.read([](const LocalGp& l) { return l.pool_bytes(); }); })
      .def_property_readonly("kept_bytes", [](PyLocalGp& self) { return self.read([](const LocalGp& l) { return l.kept_bytes(); }); });
}

}  // namespace gpcomp::python
