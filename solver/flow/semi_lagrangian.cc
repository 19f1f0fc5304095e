#include "solver/flow/semi_lagrangian.h"

#include <algorithm>
#include <cmath>

namespace rowflow {

SemiLagrangian::SemiLagrangian(const Mesh& mesh, const PointLocator& locator,
                               const VelocityReconstruction& reconstruction, double courant,
                               int max_substeps, double defect_weight, bool maccormack)
    : mesh_(mesh),
      locator_(locator),
      reconstruction_(reconstruction),
      courant_(courant),
      max_substeps_(max_substeps),
      defect_weight_(defect_weight),
      maccormack_(maccormack) {
  edge_scale_m_.resize(mesh.num_edges());
  for (int j = 0; j < mesh.num_edges(); ++j) {
    double s = mesh.edge_length_m(j);
    for (int c : mesh.edge_cells(j)) {
      if (c < 0) continue;
      for (int a = 0; a < 3; ++a) s = std::min(s, mesh.edge_length_m(mesh.cell_edge(c, a)));
    }
    edge_scale_m_[j] = s;
  }
  std::vector<char> open_node(mesh.num_nodes(), 0);
  for (int j = 0; j < mesh.num_edges(); ++j)
    if (mesh.is_boundary_edge(j) && mesh.edge_boundary_kind(j) == BoundaryKind::kOpen)
      for (int n : mesh.edge_nodes(j)) open_node[n] = 1;
  touches_open_.assign(mesh.num_cells(), 0);
  for (int c = 0; c < mesh.num_cells(); ++c)
    for (int n : mesh.cell_nodes(c)) touches_open_[c] |= open_node[n];
}

void CharacteristicTrace::Clear(int num_paths) {
  offset.assign(1, 0);
  offset.reserve(num_paths + 1);
  cell.clear();
  point_m.clear();
  substep_s.assign(num_paths, 0.0);
  end.assign(num_paths, kZero);
  forward_offset.clear();
  forward_cell.clear();
  forward_point_m.clear();
  forward_substep_s.clear();
  hat_m_s.resize(0, 0);
}

void SemiLagrangian::Advect(const Eigen::MatrixXd& u, const Eigen::Vector2d& u_ext, double dt,
                            Eigen::MatrixXd* fu,
                            std::vector<std::vector<Eigen::Vector2d>>* cell_vectors,
                            CharacteristicTrace* trace) const {
  const int nl = static_cast<int>(u.rows());
  const int ne = mesh_.num_edges();
  if (trace) trace->Clear(nl * ne);
  fu->resize(u.rows(), u.cols());
  cell_vectors->resize(nl);
  std::vector<Eigen::Vector2d> nodal;
  std::vector<char> interior(maccormack_ ? ne : 0, 0);
  for (int k = 0; k < nl; ++k) {
    const Eigen::VectorXd uk = u.row(k).transpose();
    reconstruction_.CellVectors(uk, &(*cell_vectors)[k]);
    reconstruction_.NodalVectors((*cell_vectors)[k], &nodal);
    auto velocity = [&](int cell, const Eigen::Vector2d& x) -> Eigen::Vector2d {
      return reconstruction_.Interpolate(nodal, cell, locator_.Barycentric(cell, x));
    };
    for (int j = 0; j < mesh_.num_edges(); ++j) {
      if (mesh_.is_boundary_edge(j) &&
          mesh_.edge_boundary_kind(j) == BoundaryKind::kWall) {
        (*fu)(k, j) = 0.0;
        if (trace) trace->offset.push_back(static_cast<int>(trace->cell.size()));
        continue;
      }
      Eigen::Vector2d x = mesh_.edge_midpoint(j);
      int cell = mesh_.edge_cells(j)[0];
      Eigen::Vector2d v = velocity(cell, x);
      const double v_start_n = v.dot(mesh_.edge_normal(j));
      const int m = std::clamp(
          static_cast<int>(std::ceil(v.norm() * dt / (courant_ * edge_scale_m_[j]))), 1,
          max_substeps_);
      const double h = dt / m;
      signed char end = CharacteristicTrace::kInterior;
      if (trace) {
        trace->cell.push_back(cell);
        trace->point_m.push_back(x);
      }
      for (int s = 0; s < m; ++s) {
        const Eigen::Vector2d target = x - h * v;
        const PointLocator::Walk w = locator_.Locate(cell, target);
        if (!w.inside) {
          if (w.exit_edge >= 0 && mesh_.edge_boundary_kind(w.exit_edge) == BoundaryKind::kOpen) {
            v = u_ext;
            end = CharacteristicTrace::kExterior;
          }
          // Through a wall: stay at the last point inside.
          break;
        }
        cell = w.cell;
        x = target;
        v = velocity(cell, x);
        if (trace) {
          trace->cell.push_back(cell);
          trace->point_m.push_back(x);
        }
      }
      (*fu)(k, j) = defect_weight_ > 0 ? v.dot(mesh_.edge_normal(j)) + defect_weight_ * (u(k, j) - v_start_n)
                                       : v.dot(mesh_.edge_normal(j));
      if (trace) {
        const int path = k * ne + j;
        trace->substep_s[path] = h;
        trace->end[path] = end;
        trace->offset.push_back(static_cast<int>(trace->cell.size()));
      }
      if (maccormack_) interior[j] = end == CharacteristicTrace::kInterior;
    }
    if (maccormack_) {
      if (trace) {
        if (k == 0) {
          trace->forward_offset.assign(1, 0);
          trace->forward_substep_s.assign(static_cast<size_t>(nl) * ne, 0.0);
          trace->hat_m_s.resize(nl, ne);
        }
        trace->hat_m_s.row(k) = fu->row(k);
      }
      CorrectRoundTrip(u.row(k).transpose(), nodal, interior, dt, fu->row(k), k, trace);
    }
  }
}

void SemiLagrangian::CorrectRoundTrip(const Eigen::VectorXd& uk,
                                      const std::vector<Eigen::Vector2d>& nodal_u,
                                      const std::vector<char>& interior, double dt,
                                      Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> fuk,
                                      int layer, CharacteristicTrace* trace) const {
  const Eigen::VectorXd hat = fuk.transpose();
  std::vector<Eigen::Vector2d> hat_cells, hat_nodal;
  reconstruction_.CellVectors(hat, &hat_cells);
  reconstruction_.NodalVectors(hat_cells, &hat_nodal);
  const int ne = mesh_.num_edges();
  for (int j = 0; j < ne; ++j) {
    const size_t path_start = trace ? trace->forward_cell.size() : 0;
    const auto close_path = [&](bool corrected, double h) {
      if (!trace) return;
      if (!corrected) {
        trace->forward_cell.resize(path_start);
        trace->forward_point_m.resize(path_start);
      }
      trace->forward_substep_s[static_cast<size_t>(layer) * ne + j] = corrected ? h : 0.0;
      trace->forward_offset.push_back(static_cast<int>(trace->forward_cell.size()));
    };
    if (!interior[j] || mesh_.is_boundary_edge(j)) {
      close_path(false, 0.0);
      continue;
    }
    Eigen::Vector2d x = mesh_.edge_midpoint(j);
    int cell = mesh_.edge_cells(j)[0];
    Eigen::Vector2d v = reconstruction_.Interpolate(nodal_u, cell, locator_.Barycentric(cell, x));
    const int m = std::clamp(
        static_cast<int>(std::ceil(v.norm() * dt / (courant_ * edge_scale_m_[j]))), 1,
        max_substeps_);
    const double h = dt / m;
    bool inside = true;
    if (trace) {
      trace->forward_cell.push_back(cell);
      trace->forward_point_m.push_back(x);
    }
    for (int s = 0; s < m && inside; ++s) {
      const PointLocator::Walk w = locator_.Locate(cell, x + h * v);
      inside = w.inside;
      if (!inside) break;
      cell = w.cell;
      x += h * v;
      if (trace) {
        trace->forward_cell.push_back(cell);
        trace->forward_point_m.push_back(x);
      }
      if (s + 1 < m) v = reconstruction_.Interpolate(nodal_u, cell, locator_.Barycentric(cell, x));
    }
    const bool corrected = inside && !touches_open_[cell];
    close_path(corrected, h);
    if (!corrected) continue;
    const double tilde =
        reconstruction_.Interpolate(hat_nodal, cell, locator_.Barycentric(cell, x))
            .dot(mesh_.edge_normal(j));
    fuk[j] = hat[j] + 0.5 * (uk[j] - tilde);
  }
}

}  // namespace rowflow
