#include "solver/contact/hull_samples.h"

#include <algorithm>
#include <cmath>

namespace rowflow {

double HullSamples::MeanSurface(int slot, double head_m) const {
  const int q = samples_per_cell;
  const double* p = &psi_m[static_cast<size_t>(slot) * q];
  double s = 0.0;
  for (int k = 0; k < q; ++k) s += std::min(head_m, p[k]);
  return s / q;
}

std::vector<Eigen::Vector3d> SubgridBarycentres(int r) {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < r; ++i)
    for (int j = 0; i + j < r; ++j) {
      const int k = r - 1 - i - j;
      out.emplace_back((i + 1.0 / 3) / r, (j + 1.0 / 3) / r, (k + 1.0 / 3) / r);
    }
  for (int i = 0; i < r - 1; ++i)
    for (int j = 0; i + j < r - 1; ++j) {
      const int k = r - 2 - i - j;
      out.emplace_back((i + 2.0 / 3) / r, (j + 2.0 / 3) / r, (k + 2.0 / 3) / r);
    }
  return out;
}

void SampleHull(const Mesh& mesh, const HullShape& shape, const HullPose& pose, int r,
                HullSamples* s) {
  const std::vector<Eigen::Vector3d> bary = SubgridBarycentres(r);
  const int q = static_cast<int>(bary.size());
  s->samples_per_cell = q;
  s->cells.clear();
  s->psi_m.clear();
  s->grad_psi.clear();
  s->points_m.clear();
  s->slot_of_cell.assign(mesh.num_cells(), -1);
  // World footprint box: the body box rotated by pitch about the reference.
  const Eigen::Vector2d lo = shape.footprint_min_m(), hi = shape.footprint_max_m();
  const double c = std::cos(pose.pitch_rad), sn = std::abs(std::sin(pose.pitch_rad));
  const double reach = shape.max_depth_m() * sn;
  const double x0 = pose.x_m + std::min(lo.x() * c, hi.x() * c) - reach;
  const double x1 = pose.x_m + std::max(lo.x() * c, hi.x() * c) + reach;
  const double y0 = pose.y_m + lo.y(), y1 = pose.y_m + hi.y();
  for (int i = 0; i < mesh.num_cells(); ++i) {
    const auto& t = mesh.cell_nodes(i);
    Eigen::Vector2d bmin = mesh.node(t[0]), bmax = mesh.node(t[0]);
    for (int a = 1; a < 3; ++a) {
      bmin = bmin.cwiseMin(mesh.node(t[a]));
      bmax = bmax.cwiseMax(mesh.node(t[a]));
    }
    if (bmax.x() < x0 || bmin.x() > x1 || bmax.y() < y0 || bmin.y() > y1) continue;
    s->slot_of_cell[i] = static_cast<int>(s->cells.size());
    s->cells.push_back(i);
    for (const auto& b : bary) {
      const Eigen::Vector2d p =
          b[0] * mesh.node(t[0]) + b[1] * mesh.node(t[1]) + b[2] * mesh.node(t[2]);
      Eigen::Vector2d g;
      s->psi_m.push_back(EvaluatePsi(shape, pose, p.x(), p.y(), &g));
      s->grad_psi.push_back(g);
      s->points_m.push_back(p);
    }
  }
}

void ResampleHull(const HullShape& shape, const HullPose& pose, HullSamples* s) {
  for (size_t k = 0; k < s->points_m.size(); ++k)
    s->psi_m[k] = EvaluatePsi(shape, pose, s->points_m[k].x(), s->points_m[k].y(), &s->grad_psi[k]);
}

}  // namespace rowflow
