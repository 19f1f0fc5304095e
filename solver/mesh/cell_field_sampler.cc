#include "solver/mesh/cell_field_sampler.h"

namespace rowflow {

CellFieldSampler::CellFieldSampler(const Mesh& mesh, const PointLocator& locator)
    : mesh_(mesh), locator_(locator) {}

Eigen::VectorXd CellFieldSampler::NodalValues(const Eigen::VectorXd& cell) const {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(mesh_.num_nodes());
  Eigen::VectorXd w = Eigen::VectorXd::Zero(mesh_.num_nodes());
  for (int i = 0; i < mesh_.num_cells(); ++i)
    for (int n : mesh_.cell_nodes(i)) {
      v[n] += mesh_.cell_area_m2(i) * cell[i];
      w[n] += mesh_.cell_area_m2(i);
    }
  return v.cwiseQuotient(w);
}

std::optional<double> CellFieldSampler::Sample(const Eigen::VectorXd& nodal,
                                               const Eigen::Vector2d& p, int* hint) const {
  const PointLocator::Walk w = (hint && *hint >= 0) ? locator_.Locate(*hint, p)
                                                    : locator_.LocateFromScratch(p);
  if (!w.inside) return std::nullopt;
  if (hint) *hint = w.cell;
  const Eigen::Vector3d b = locator_.Barycentric(w.cell, p);
  const auto& t = mesh_.cell_nodes(w.cell);
  return b[0] * nodal[t[0]] + b[1] * nodal[t[1]] + b[2] * nodal[t[2]];
}

Eigen::Vector2d CellFieldSampler::Gradient(const Eigen::VectorXd& nodal, int cell) const {
  const auto& t = mesh_.cell_nodes(cell);
  const Eigen::Matrix2d& gb = locator_.BarycentricGradient(cell);
  return gb.row(0).transpose() * (nodal[t[1]] - nodal[t[0]]) + gb.row(1).transpose() * (nodal[t[2]] - nodal[t[0]]);
}

}  // namespace rowflow
