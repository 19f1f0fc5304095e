// Continuous (P1) reconstruction of a piecewise-constant cell field: nodal
// values by area-weighted averaging of the cells around each node, then
// linear interpolation in the triangle containing the point. Used by probes,
// the wake analysis and (later) the observation operator of calibration,
// which needs a field with a useful derivative in position.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "solver/mesh/point_locator.h"

namespace rowflow {

class CellFieldSampler {
 public:
  CellFieldSampler(const Mesh& mesh, const PointLocator& locator);
  // Nodal values of a cell field (one value per cell).
  Eigen::VectorXd NodalValues(const Eigen::VectorXd& cell_values) const;
  // Value at p; nullopt outside omega. `hint` is a starting cell (updated).
  std::optional<double> Sample(const Eigen::VectorXd& nodal_values, const Eigen::Vector2d& p,
                               int* hint = nullptr) const;
  // Gradient of the nodal values' P1 interpolant in `cell` (per metre).
  Eigen::Vector2d Gradient(const Eigen::VectorXd& nodal_values, int cell) const;

 private:
  const Mesh& mesh_;
  const PointLocator& locator_;
};

}  // namespace rowflow
