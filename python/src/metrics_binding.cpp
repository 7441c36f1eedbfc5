// gpcomp.metrics: gp-eval's accuracy and calibration metrics (train/metrics.hpp) on arrays, one
// dict per output in metrics_to_json's form.
#include <optional>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/metrics.hpp"

namespace gpcomp::python {

void bind_metrics(py::module_& m) {
  m.def(
      "_metrics",
      [](const DoubleArray& y, const DoubleArray& mean, const std::optional<DoubleArray>& std,
         const std::optional<DoubleArray>& training_mean, const std::optional<DoubleArray>& training_variance,
         std::vector<std::string> names) {
        const Eigen::Map<const RowMatrix> targets = as_columns(y, "y");
        const Eigen::Map<const RowMatrix> means = as_columns(mean, "mean");
        if (means.rows() != targets.rows() || means.cols() != targets.cols()) {
          throw Error(ErrorCode::usage, "mean must have y's shape");
        }
        std::optional<Eigen::Map<const RowMatrix>> stddev;
        if (std) {
          stddev.emplace(as_columns(*std, "std"));
          if (stddev->rows() != targets.rows() || stddev->cols() != targets.cols()) throw Error(ErrorCode::usage, "std must have y's shape");
        }
        if (training_mean.has_value() != training_variance.has_value()) {
          throw Error(ErrorCode::usage, "training_mean and training_variance go together (MSLL's trivial model)");
        }
        const Eigen::Index outputs = targets.cols();
        const auto per_output = [&](const std::optional<DoubleArray>& values, const char* what) {
          if (!values) return Eigen::VectorXd();
          const Eigen::Map<const RowMatrix> v = as_columns(*values, what);
          if (v.size() != outputs) throw Error(ErrorCode::usage, std::string(what) + " needs one value per output");
          return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), outputs));
        };
        const Eigen::VectorXd train_mean = per_output(training_mean, "training_mean");
        const Eigen::VectorXd train_var = per_output(training_variance, "training_variance");
        if (!names.empty() && static_cast<Eigen::Index>(names.size()) != outputs) {
          throw Error(ErrorCode::usage, "names needs one name per output");
        }
        py::list result;
        for (Eigen::Index o = 0; o < outputs; ++o) {
          const Eigen::VectorXd yo = targets.col(o), mo = means.col(o);
          Eigen::VectorXd so;
          if (stddev) so = stddev->col(o);
          std::optional<train::TrainingMoments> moments;
          if (train_mean.size() > 0) moments = train::TrainingMoments{train_mean[o], train_var[o]};
          const std::string name = names.empty() ? (outputs == 1 ? std::string("y") : "y" + std::to_string(o + 1))
                                                 : names[static_cast<std::size_t>(o)];
          const train::OutputMetrics metrics = train::compute_output_metrics(
              {yo.data(), static_cast<std::size_t>(yo.size())}, {mo.data(), static_cast<std::size_t>(mo.size())},
              {so.data(), static_cast<std::size_t>(so.size())}, moments, name);
          result.append(to_python(train::metrics_to_json(metrics)));
        }
        return result;
      },
      py::arg("y"), py::arg("mean"), py::arg("std"), py::arg("training_mean"), py::arg("training_variance"), py::arg("names"));
}

}  // namespace gpcomp::python
