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

void VelocityReconstruction::AddCellVectorsTranspose(const std::vector<Eigen::Vector2d>& cell_bar,
                                                     Eigen::Ref<Eigen::VectorXd> u_bar) const {
  for (int i = 0; i < mesh_.num_cells(); ++i)
    for (int a = 0; a < 3; ++a) u_bar[mesh_.cell_edge(i, a)] += perot_weight_[i][a].dot(cell_bar[i]);
}

void VelocityReconstruction::AddNodalVectorsTranspose(const std::vector<Eigen::Vector2d>& nodal_bar,
                                                      std::vector<Eigen::Vector2d>* cell_bar) const {
  for (int i = 0; i < mesh_.num_cells(); ++i)
    for (int v : mesh_.cell_nodes(i))
      (*cell_bar)[i] += mesh_.cell_area_m2(i) * inverse_node_area_[v] * nodal_bar[v];
}

Eigen::Vector2d VelocityReconstruction::Interpolate(const std::vector<Eigen::Vector2d>& nodal,
                                                    int cell, const Eigen::Vector3d& b) const {
  const auto& t = mesh_.cell_nodes(cell);
  return b[0] * nodal[t[0]] + b[1] * nodal[t[1]] + b[2] * nodal[t[2]];
}

}  // namespace rowflow
