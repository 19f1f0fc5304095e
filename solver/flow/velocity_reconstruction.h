// Reconstruction of a horizontal velocity vector field from the edge-normal
// (RT0) degrees of freedom of one layer: cell vectors by Perot's formula
// u_i = (1/A_i) sum_edges s L_j u_j (m_j - c_i), exact for uniform fields, and
// nodal vectors by area-weighted averaging, interpolated linearly (P1) for
// the semi-Lagrangian foot points.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "solver/mesh/mesh.h"
#include "solver/mesh/point_locator.h"

namespace rowflow {

class VelocityReconstruction {
 public:
  explicit VelocityReconstruction(const Mesh& mesh);

  // u_edge: one value per edge (m/s). cell_vectors: one per cell.
  void CellVectors(const Eigen::Ref<const Eigen::VectorXd>& u_edge,
                   std::vector<Eigen::Vector2d>* cell_vectors) const;
  void NodalVectors(const std::vector<Eigen::Vector2d>& cell_vectors,
                    std::vector<Eigen::Vector2d>* nodal_vectors) const;
  // P1 interpolation of nodal vectors at barycentric coordinates b in cell.
  Eigen::Vector2d Interpolate(const std::vector<Eigen::Vector2d>& nodal_vectors, int cell,
                              const Eigen::Vector3d& b) const;
  // Transposes of the two linear maps (the adjoint sweep's): adds C^T
  // cell_bar to u_edge_bar, and N^T nodal_bar to cell_bar.
  void AddCellVectorsTranspose(const std::vector<Eigen::Vector2d>& cell_bar,
                               Eigen::Ref<Eigen::VectorXd> u_edge_bar) const;
  void AddNodalVectorsTranspose(const std::vector<Eigen::Vector2d>& nodal_bar,
                                std::vector<Eigen::Vector2d>* cell_bar) const;
 private:
  const Mesh& mesh_;
  // Per cell, per local edge: s L_j (m_j - c_i) / A_i.
  std::vector<std::array<Eigen::Vector2d, 3>> perot_weight_;
  // Per node: 1 / (sum of adjacent cell areas).
  std::vector<double> inverse_node_area_;
};

}  // namespace rowflow
