#include "gpcomp/train/time_series.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "gpcomp/runtime/error.hpp"

namespace gpcomp::train {
namespace {

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// Rows [begin, end) of one label, cut where time does not increase or a step is a gap.
void cut_block(const Eigen::Ref<const Eigen::VectorXd>& time, Eigen::Index begin, Eigen::Index end, double gap_factor,
               std::vector<TimeRun>& runs) {
  std::vector<double> steps;
  for (Eigen::Index i = begin + 1; i < end; ++i) {
    if (time[i] > time[i - 1]) steps.push_back(time[i] - time[i - 1]);
  }
  const double limit = std::isinf(gap_factor) ? gap_factor : gap_factor * median(std::move(steps));
  Eigen::Index start = begin;
  for (Eigen::Index i = begin + 1; i < end; ++i) {
    const double step = time[i] - time[i - 1];
    if (!(step > 0.0) || step > limit) {
      runs.push_back({start, i});
      start = i;
    }
  }
  if (end > start) runs.push_back({start, end});
}

}  // namespace

TimeRuns time_runs(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& labels,
                   double gap_factor) {
  const Eigen::Index n = time.size();
  if (labels.size() != 0 && labels.size() != n) {
    throw Error(ErrorCode::usage, "time_runs: " + std::to_string(labels.size()) + " run labels for " + std::to_string(n) + " rows");
  }
  if (!(gap_factor > 1.0)) throw Error(ErrorCode::usage, "time_runs: the gap factor must be above 1");
  if (!time.allFinite()) throw Error(ErrorCode::usage, "time_runs: the time column is not finite everywhere");
  TimeRuns result;
  Eigen::Index begin = 0;
  for (Eigen::Index i = 1; i <= n; ++i) {
    if (i == n || (labels.size() != 0 && labels[i] != labels[i - 1])) {
      cut_block(time, begin, i, gap_factor, result.runs);
      begin = i;
    }
  }
  std::vector<double> steps;
  for (const TimeRun& run : result.runs) {
    for (Eigen::Index i = run.begin + 1; i < run.end; ++i) steps.push_back(time[i] - time[i - 1]);
  }
  result.step = median(std::move(steps));
  return result;
}

AutocorrelationTime autocorrelation_time(const Eigen::Ref<const Eigen::VectorXd>& residual, const TimeRuns& runs,
                                         double threshold, Eigen::Index max_lag) {
  Eigen::Index rows = 0, longest = 0;
  for (const TimeRun& run : runs.runs) {
    rows = std::max(rows, run.end);
    longest = std::max(longest, run.end - run.begin);
  }
  if (rows > residual.size()) {
    throw Error(ErrorCode::usage, "autocorrelation_time: the runs cover " + std::to_string(rows) + " rows, the residual has " +
                                      std::to_string(residual.size()));
  }
  if (!(threshold > -1.0 && threshold < 1.0)) throw Error(ErrorCode::usage, "autocorrelation_time: the threshold must be in (-1, 1)");
  if (max_lag <= 0) max_lag = std::max<Eigen::Index>(1, longest / 2);
  AutocorrelationTime result;
  result.rho.push_back(1.0);
  const Eigen::VectorXd centred = residual.array() - residual.mean();
  const double c0 = centred.squaredNorm() / static_cast<double>(std::max<Eigen::Index>(1, residual.size()));
  for (Eigen::Index k = 1; k <= max_lag; ++k) {
    double sum = 0.0;
    Eigen::Index pairs = 0;
    for (const TimeRun& run : runs.runs) {
      const Eigen::Index n = run.end - run.begin - k;
      if (n <= 0) continue;
      sum += centred.segment(run.begin, n).dot(centred.segment(run.begin + k, n));
      pairs += n;
    }
    // A constant residual (c0 = 0) is uncorrelated; so is a lag no run is long enough for.
    const double rho = c0 > 0.0 && pairs > 0 ? sum / static_cast<double>(pairs) / c0 : 0.0;
    result.rho.push_back(rho);
    if (rho < threshold) {
      result.steps = k;
      result.reached = true;
      break;
    }
  }
  if (!result.reached) result.steps = max_lag + 1;
  result.seconds = static_cast<double>(result.steps) * runs.step;
  return result;
}

std::vector<Eigen::Index> thin_rows(const Eigen::Ref<const Eigen::VectorXd>& time, const TimeRuns& runs, double spacing) {
  if (std::isnan(spacing)) throw Error(ErrorCode::usage, "thin_rows: the spacing is not a number");
  std::vector<Eigen::Index> kept;
  // Times carry rounding (t = k dt written in decimal): a row one spacing later by a few ulps counts.
  const double slack = 1e-9 * std::max(spacing, 0.0);
  for (const TimeRun& run : runs.runs) {
    if (run.end > time.size()) throw Error(ErrorCode::usage, "thin_rows: a run ends past the time column");
    double last = 0.0;
    for (Eigen::Index i = run.begin; i < run.end; ++i) {
      if (i == run.begin || !(spacing > 0.0) || time[i] - last >= spacing - slack) {
        kept.push_back(i);
        last = time[i];
      }
    }
  }
  return kept;
}

double crossing_time(const AutocorrelationTime& a, double threshold) {
  const Eigen::Index k = a.steps;
  if (!a.reached || k < 1 || static_cast<Eigen::Index>(a.rho.size()) <= k) return a.seconds;
  const double above = a.rho[static_cast<std::size_t>(k - 1)], below = a.rho[static_cast<std::size_t>(k)];
  if (!(above > below)) return a.seconds;
  const double step = a.seconds / static_cast<double>(k);
  return step * (static_cast<double>(k - 1) + (above - threshold) / (above - below));
}

}  // namespace gpcomp::train
