#include "solver/flow/velocity_reconstruction.h"

namespace rowflow {

VelocityReconstruction::VelocityReconstruction(const Mesh& mesh) : mesh_(mesh) {
  perot_weight_.resize(mesh.num_cells());
  for (int i = 0; i < mesh.num_cells(); ++i)
    for (int a = 0; a < 3; ++a) {
      const int j = mesh.cell_edge(i, a);
      perot_weight_[i][a] = mesh.cell_edge_sign(i, a) * mesh.edge_length_m(j) *
                            (mesh.edge_midpoint(j) - mesh.cell_circumcentre(i)) /
                            mesh.cell_area_m2(i);
    }
  rt0_weight_.resize(mesh.num_cells());
  for (int i = 0; i < mesh.num_cells(); ++i)
    for (int a = 0; a < 3; ++a)
      rt0_weight_[i][a] = mesh.cell_edge_sign(i, a) * mesh.edge_length_m(mesh.cell_edge(i, a)) /
                          (2.0 * mesh.cell_area_m2(i));
  inverse_node_area_.assign(mesh.num_nodes(), 0.0);
  for (int n = 0; n < mesh.num_nodes(); ++n) {
    double s = 0.0;
    for (int i : mesh.node_cells(n)) s += mesh.cell_area_m2(i);
    inverse_node_area_[n] = s > 0 ? 1.0 / s : 0.0;
  }
}

void VelocityReconstruction::CellVectors(const Eigen::Ref<const Eigen::VectorXd>& u,
                                         std::vector<Eigen::Vector2d>* out) const {
  out->resize(mesh_.num_cells());
  for (int i = 0; i < mesh_.num_cells(); ++i) {
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    for (int a = 0; a < 3; ++a) {
      // Edge normals are stored oriented out of edge_cells[0]; the sign
      // turns u_j into the outward flux velocity of cell i.
      v += perot_weight_[i][a] * u[mesh_.cell_edge(i, a)];
    }
    (*out)[i] = v;
  }
}

void VelocityReconstruction::NodalVectors(const std::vector<Eigen::Vector2d>& cell,
                                          std::vector<Eigen::Vector2d>* nodal) const {
  nodal->assign(mesh_.num_nodes(), Eigen::Vector2d::Zero());
  for (int i = 0; i < mesh_.num_cells(); ++i)
    for (int v : mesh_.cell_nodes(i)) (*nodal)[v] += mesh_.cell_area_m2(i) * cell[i];
  for (int n = 0; n < mesh_.num_nodes(); ++n) (*nodal)[n] *= inverse_node_area_[n];
}

Eigen::Vector2d VelocityReconstruction::Interpolate(const std::vector<Eigen::Vector2d>& nodal,
                                                    int cell, const Eigen::Vector3d& b) const {
  const auto& t = mesh_.cell_nodes(cell);
  return b[0] * nodal[t[0]] + b[1] * nodal[t[1]] + b[2] * nodal[t[2]];
}

}  // namespace rowflow

namespace rowflow {

void VelocityReconstruction::MidpointVectors(const Eigen::Ref<const Eigen::VectorXd>& u,
                                             const std::vector<Eigen::Vector2d>& cell,
                                             std::vector<Eigen::Vector2d>* mid) const {
  mid->resize(mesh_.num_edges());
  for (int j = 0; j < mesh_.num_edges(); ++j) {
    const auto& c = mesh_.edge_cells(j);
    const Eigen::Vector2d& n = mesh_.edge_normal(j);
    const Eigen::Vector2d t(-n.y(), n.x());
    const Eigen::Vector2d mean = c[1] < 0 ? cell[c[0]] : 0.5 * (cell[c[0]] + cell[c[1]]);
    (*mid)[j] = u[j] * n + mean.dot(t) * t;
  }
}

Eigen::Vector2d VelocityReconstruction::InterpolateP2(const std::vector<Eigen::Vector2d>& nodal,
                                                      const std::vector<Eigen::Vector2d>& mid,
                                                      int cell, const Eigen::Vector3d& b) const {
  const auto& t = mesh_.cell_nodes(cell);
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  for (int a = 0; a < 3; ++a) {
    v += b[a] * (2 * b[a] - 1) * nodal[t[a]];
    v += 4 * b[(a + 1) % 3] * b[(a + 2) % 3] * mid[mesh_.cell_edge(cell, a)];
  }
  return v;
}

Eigen::Vector2d VelocityReconstruction::EvaluateRt0(const Eigen::Ref<const Eigen::VectorXd>& u,
                                                    int cell, const Eigen::Vector2d& x) const {
  const auto& t = mesh_.cell_nodes(cell);
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  for (int a = 0; a < 3; ++a)
    v += rt0_weight_[cell][a] * u[mesh_.cell_edge(cell, a)] * (x - mesh_.node(t[a]));
  return v;
}

}  // namespace rowflow
