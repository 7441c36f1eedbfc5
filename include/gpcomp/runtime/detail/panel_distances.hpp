// Internal to the gpcomp libraries (a detail/ header: installed for them, not part of the API).
// Squared distances from one scaled point to many, over rows packed in panels: the distance
// kernel of the one-row driver (predictor) and of the square driver (training K, column by column).
//
// pack_panels stores the N scaled rows (Z / l, N x d) as ceil(N / kPanelRows) panels of kPanelRows
// rows, the last one padded with zero rows; panel b is column b, its d input columns one after
// the other:  panels(k * kPanelRows + j, b) = Zs(b * kPanelRows + j, k).
// The distances of one panel then accumulate over k in registers (kPanelRows / 4 AVX vectors),
// reading memory strictly sequentially, and are stored once. The sum over k runs in input order,
// as a plain loop would, and the differences are direct (no |a|^2 + |b|^2 - 2 a.b), so duplicate
// rows give exact zeros.
#pragma once

#include <Eigen/Core>

namespace gpcomp::runtime::detail {

constexpr Eigen::Index kPanelRows = 16;

inline Eigen::Index padded_rows(Eigen::Index n) { return (n + kPanelRows - 1) / kPanelRows * kPanelRows; }

inline Eigen::MatrixXd pack_panels(const Eigen::MatrixXd& scaled) {
  const Eigen::Index n = scaled.rows(), d = scaled.cols();
  Eigen::MatrixXd packed = Eigen::MatrixXd::Zero(kPanelRows * d, padded_rows(n) / kPanelRows);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index k = 0; k < d; ++k) packed(k * kPanelRows + i % kPanelRows, i / kPanelRows) = scaled(i, k);
  }
  return packed;
}

// r2[(b - first_panel) * kPanelRows + j] = |row b * kPanelRows + j  -  point|^2 for the panels
// b >= first_panel (padding rows included); point has d entries.
inline void panel_squared_distances(const Eigen::MatrixXd& panels, Eigen::Index first_panel, const double* point,
                                    Eigen::Index d, double* r2) noexcept {
  using Panel = Eigen::Array<double, kPanelRows, 1>;
  for (Eigen::Index b = first_panel; b < panels.cols(); ++b) {
    const double* p = panels.col(b).data();
    Panel acc = (Eigen::Map<const Panel>(p) - point[0]).square();
    for (Eigen::Index k = 1; k < d; ++k) acc += (Eigen::Map<const Panel>(p + k * kPanelRows) - point[k]).square();
    Eigen::Map<Panel>(r2 + (b - first_panel) * kPanelRows) = acc;
  }
}

}  // namespace gpcomp::runtime::detail
