// A hull given by an offset table: stations x_b (toward the bow) with the
// half-breadth b(x) and depth d(x) of the section below the deck plane, read
// from CSV with header "x_m,half_breadth_m,depth_m". Sections are elliptic,
// r_hat = -d(x) sqrt(1 - (y / b(x))^2), with b and d interpolated linearly
// between stations and zero beyond the end stations.
#pragma once

#include <string>
#include <vector>

#include "solver/hull/hull_shape.h"

namespace rowflow {

class OffsetTableHull final : public HullShapeFromDepth<OffsetTableHull> {
 public:
  struct Station {
    double x_m, half_breadth_m, depth_m;
  };
  explicit OffsetTableHull(std::vector<Station> stations, std::string source = "offset table");
  // Throws std::invalid_argument naming the file, line and column on bad input.
  static OffsetTableHull FromCsv(const std::string& path);

  Eigen::Vector2d footprint_min_m() const override;
  Eigen::Vector2d footprint_max_m() const override;
  double max_depth_m() const override { return max_depth_m_; }
  std::string name() const override { return "offset_table"; }

 private:
  friend class HullShapeFromDepth<OffsetTableHull>;
  // r_hat and (when gx, gy are not null) its gradient (HullShapeFromDepth).
  template <typename T>
  T DepthT(const T& x, const T& y, T* gx, T* gy) const;
  std::vector<Station> stations_;
  double max_half_breadth_m_ = 0, max_depth_m_ = 0;
};

}  // namespace rowflow
