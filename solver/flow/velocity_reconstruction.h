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
  // Edge-midpoint vectors: the normal component is the dof u_j itself, the
  // tangential one the mean of the adjacent cells' vectors.
  void MidpointVectors(const Eigen::Ref<const Eigen::VectorXd>& u_edge,
                       const std::vector<Eigen::Vector2d>& cell_vectors,
                       std::vector<Eigen::Vector2d>* midpoint_vectors) const;
  // P2 (Lagrange, vertices and edge midpoints) interpolation at barycentric
  // coordinates b: exact at edge midpoints, so a zero displacement returns
  // u_j and the interpolation adds no smoothing there.
  Eigen::Vector2d InterpolateP2(const std::vector<Eigen::Vector2d>& nodal_vectors,
                                const std::vector<Eigen::Vector2d>& midpoint_vectors, int cell,
                                const Eigen::Vector3d& b) const;
  // The lowest-order Raviart-Thomas field itself at point x of `cell`:
  // u(x) = sum_a s_a u_a L_a / (2 A) (x - p_a), p_a the vertex opposite edge
  // a. Its normal component on every edge of the cell is that edge's dof, so
  // a zero displacement returns u_j exactly (no smoothing).
  Eigen::Vector2d EvaluateRt0(const Eigen::Ref<const Eigen::VectorXd>& u_edge, int cell,
                              const Eigen::Vector2d& x) const;

 private:
  const Mesh& mesh_;
  // Per cell, per local edge: s L_j (m_j - c_i) / A_i.
  std::vector<std::array<Eigen::Vector2d, 3>> perot_weight_;
  // Per cell, per local edge: s L_a / (2 A).
  std::vector<std::array<double, 3>> rt0_weight_;
  // Per node: 1 / (sum of adjacent cell areas).
  std::vector<double> inverse_node_area_;
};

}  // namespace rowflow
