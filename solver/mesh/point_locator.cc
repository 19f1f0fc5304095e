#include "solver/mesh/point_locator.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace rowflow {

PointLocator::PointLocator(const Mesh& mesh) : mesh_(mesh) {
  inverse_.resize(mesh.num_cells());
  for (int i = 0; i < mesh.num_cells(); ++i) {
    const auto& t = mesh.cell_nodes(i);
    Eigen::Matrix2d m;
    m.col(0) = mesh.node(t[1]) - mesh.node(t[0]);
    m.col(1) = mesh.node(t[2]) - mesh.node(t[0]);
    inverse_[i] = m.inverse();
  }
  const Eigen::Vector2d lo = mesh.bbox_min(), hi = mesh.bbox_max();
  grid_step_m_ = std::max(mesh.mean_edge_length_m(), 1e-9);
  grid_origin_ = lo;
  grid_nx_ = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / grid_step_m_)));
  grid_ny_ = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / grid_step_m_)));
  grid_cell_.assign(static_cast<size_t>(grid_nx_) * grid_ny_, -1);
  for (int i = 0; i < mesh.num_cells(); ++i) {
    const Eigen::Vector2d c = mesh.cell_centroid(i);
    const int gx = std::clamp(static_cast<int>((c.x() - lo.x()) / grid_step_m_), 0, grid_nx_ - 1);
    const int gy = std::clamp(static_cast<int>((c.y() - lo.y()) / grid_step_m_), 0, grid_ny_ - 1);
    grid_cell_[static_cast<size_t>(gy) * grid_nx_ + gx] = i;
  }
  // Fill empty buckets with a neighbour's cell.
  for (int pass = 0; pass < 4; ++pass)
    for (int gy = 0; gy < grid_ny_; ++gy)
      for (int gx = 0; gx < grid_nx_; ++gx) {
        int& c = grid_cell_[static_cast<size_t>(gy) * grid_nx_ + gx];
        if (c >= 0) continue;
        for (int d = 0; d < 4 && c < 0; ++d) {
          const int nx = gx + (d == 0) - (d == 1), ny = gy + (d == 2) - (d == 3);
          if (nx >= 0 && nx < grid_nx_ && ny >= 0 && ny < grid_ny_)
            c = grid_cell_[static_cast<size_t>(ny) * grid_nx_ + nx];
        }
      }
  for (int& c : grid_cell_)
    if (c < 0) c = 0;
}

Eigen::Vector3d PointLocator::Barycentric(int cell, const Eigen::Vector2d& p) const {
  const Eigen::Vector2d l = inverse_[cell] * (p - mesh_.node(mesh_.cell_nodes(cell)[0]));
  return {1.0 - l.x() - l.y(), l.x(), l.y()};
}

PointLocator::Walk PointLocator::Locate(int cell, const Eigen::Vector2d& p, int max_steps) const {
  Walk w;
  int previous = -1;
  for (int step = 0; step < max_steps; ++step) {
    const Eigen::Vector3d b = Barycentric(cell, p);
    int a_min = 0;
    if (b[1] < b[a_min]) a_min = 1;
    if (b[2] < b[a_min]) a_min = 2;
    if (b[a_min] >= -1e-12) {
      w.cell = cell;
      w.inside = true;
      return w;
    }
    // Leave across the edge opposite the most negative coordinate; if that
    // leads back, try the second most negative one (avoids ping-pong).
    int next = mesh_.cell_neighbour(cell, a_min);
    int edge = mesh_.cell_edge(cell, a_min);
    if (next == previous && next >= 0) {
      int a2 = -1;
      for (int a = 0; a < 3; ++a)
        if (a != a_min && b[a] < -1e-12 && (a2 < 0 || b[a] < b[a2])) a2 = a;
      if (a2 >= 0) {
        next = mesh_.cell_neighbour(cell, a2);
        edge = mesh_.cell_edge(cell, a2);
      }
    }
    if (next < 0) {
      w.cell = cell;
      w.inside = false;
      w.exit_edge = edge;
      return w;
    }
    previous = cell;
    cell = next;
  }
  w.cell = cell;
  return w;
}

PointLocator::Walk PointLocator::LocateFromScratch(const Eigen::Vector2d& p) const {
  const int gx = std::clamp(static_cast<int>((p.x() - grid_origin_.x()) / grid_step_m_), 0,
                            grid_nx_ - 1);
  const int gy = std::clamp(static_cast<int>((p.y() - grid_origin_.y()) / grid_step_m_), 0,
                            grid_ny_ - 1);
  return Locate(grid_cell_[static_cast<size_t>(gy) * grid_nx_ + gx], p);
}

}  // namespace rowflow
