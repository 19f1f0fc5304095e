#include "solver/mesh/rectangle_mesh.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace rowflow {

bool RectangleMeshOptions::IsValid(std::string* error) const {
  auto fail = [&](std::string msg) {
    *error = std::move(msg);
    return false;
  };
  if (!(x_max_m > x_min_m))
    return fail(fmt::format("mesh.x_max_m = {} must exceed mesh.x_min_m = {}", x_max_m, x_min_m));
  if (!(y_max_m > y_min_m))
    return fail(fmt::format("mesh.y_max_m = {} must exceed mesh.y_min_m = {}", y_max_m, y_min_m));
  if (!(spacing_m > 0))
    return fail(fmt::format("mesh.spacing_m = {} must be > 0", spacing_m));
  const double lmin = std::min(x_max_m - x_min_m, y_max_m - y_min_m);
  if (spacing_m > 0.5 * lmin)
    return fail(fmt::format("mesh.spacing_m = {} must be at most half the shorter side ({} m)",
                            spacing_m, lmin));
  const double cells = (x_max_m - x_min_m) * (y_max_m - y_min_m) /
                       (0.433 * std::pow(refine_spacing_m > 0 ? refine_spacing_m : spacing_m, 2));
  if (cells > 5e6)
    return fail(fmt::format("mesh.spacing_m = {} gives about {:.3g} triangles (limit 5e6)",
                            spacing_m, cells));
  if (refine_spacing_m != 0.0) {
    if (!(refine_spacing_m > 0 && refine_spacing_m <= spacing_m))
      return fail(fmt::format("mesh.refine_spacing_m = {} must be in (0, mesh.spacing_m = {}]",
                              refine_spacing_m, spacing_m));
    if (spacing_m / refine_spacing_m > 1.7)
      return fail(fmt::format(
          "mesh.spacing_m / mesh.refine_spacing_m = {:.3g} must be at most 1.7 "
          "(separable grading beyond that makes obtuse triangles)",
          spacing_m / refine_spacing_m));
    if (!(refine_x_max_m > refine_x_min_m && refine_y_max_m > refine_y_min_m))
      return fail("mesh.refine_* box must have refine_x_max_m > refine_x_min_m and "
                  "refine_y_max_m > refine_y_min_m");
    if (!(grading_length_m > 0))
      return fail(fmt::format("mesh.grading_length_m = {} must be > 0", grading_length_m));
  }
  return true;
}

namespace {

// Graded 1D coordinates from lo to hi: local spacing h(s) = coarse outside
// [box_lo, box_hi], fine inside, blended smoothly (cosine ramp) over `ramp`.
std::vector<double> GradedCoordinates(double lo, double hi, double coarse, double fine,
                                      double box_lo, double box_hi, double ramp, double unit) {
  // unit: nominal step in lattice units (1 for x, sqrt(3)/2 for y).
  auto h = [&](double s) {
    if (fine <= 0) return coarse * unit;
    double d = 0.0;
    if (s < box_lo) d = box_lo - s;
    else if (s > box_hi) d = s - box_hi;
    const double w = d >= ramp ? 1.0 : 0.5 - 0.5 * std::cos(M_PI * d / ramp);
    return (fine + (coarse - fine) * w) * unit;
  };
  // Integrate ds / h(s) to find the number of steps, then place points at
  // equal increments of that integral.
  const int nq = 20000;
  std::vector<double> cum(nq + 1, 0.0);
  const double ds = (hi - lo) / nq;
  for (int q = 0; q < nq; ++q) cum[q + 1] = cum[q] + ds / h(lo + (q + 0.5) * ds);
  const int n = std::max(2, static_cast<int>(std::lround(cum[nq])));
  std::vector<double> out(n + 1);
  int q = 0;
  for (int k = 0; k <= n; ++k) {
    const double target = cum[nq] * k / n;
    while (q < nq && cum[q + 1] < target) ++q;
    const double f = q < nq ? (target - cum[q]) / (cum[q + 1] - cum[q]) : 1.0;
    out[k] = lo + (q + std::clamp(f, 0.0, 1.0)) * ds;
  }
  out.front() = lo;
  out.back() = hi;
  return out;
}

// The lattice's row ordinates and column abscissae (x at half-lattice
// resolution, so that odd rows can use midpoints).
void LatticeCoordinates(const RectangleMeshOptions& o, std::vector<double>* ys,
                        std::vector<double>* xf) {
  const double s3 = std::sqrt(3.0) / 2.0;
  *ys = GradedCoordinates(o.y_min_m, o.y_max_m, o.spacing_m, o.refine_spacing_m, o.refine_y_min_m,
                          o.refine_y_max_m, o.grading_length_m, s3);
  *xf = GradedCoordinates(o.x_min_m, o.x_max_m, o.spacing_m, o.refine_spacing_m, o.refine_x_min_m,
                          o.refine_x_max_m, o.grading_length_m, 1.0);
}

}  // namespace

long long RectangleMeshTriangleCount(const RectangleMeshOptions& o) {
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument(error);
  std::vector<double> ys, xf;
  LatticeCoordinates(o, &ys, &xf);
  // Each strip between two rows zips nx + (nx + 1) edges into triangles.
  const long long nx = static_cast<long long>(xf.size()) - 1, ny = static_cast<long long>(ys.size()) - 1;
  return ny * (2 * nx + 1);
}

Mesh MakeRectangleMesh(const RectangleMeshOptions& o) {
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument(error);
  // Lattice: rows at y_r; even rows carry nodes at xi = 0, 1, ..., nx;
  // odd rows at xi = 0, 0.5, 1.5, ..., nx - 0.5, nx.
  std::vector<double> ys, xf;
  LatticeCoordinates(o, &ys, &xf);
  const int nx = static_cast<int>(xf.size()) - 1;
  const int ny = static_cast<int>(ys.size()) - 1;
  auto xmid = [&](int k) { return 0.5 * (xf[k] + xf[k + 1]); };

  std::vector<Eigen::Vector2d> nodes;
  std::vector<std::vector<int>> row_ids(ny + 1);
  for (int r = 0; r <= ny; ++r) {
    if (r % 2 == 0) {
      for (int k = 0; k <= nx; ++k) {
        row_ids[r].push_back(static_cast<int>(nodes.size()));
        nodes.emplace_back(xf[k], ys[r]);
      }
    } else {
      row_ids[r].push_back(static_cast<int>(nodes.size()));
      nodes.emplace_back(xf[0], ys[r]);
      for (int k = 0; k < nx; ++k) {
        row_ids[r].push_back(static_cast<int>(nodes.size()));
        nodes.emplace_back(xmid(k), ys[r]);
      }
      row_ids[r].push_back(static_cast<int>(nodes.size()));
      nodes.emplace_back(xf[nx], ys[r]);
    }
  }
  // Triangulate the strip between rows r and r + 1 by a zipper over the two
  // node sequences: each step closes a triangle with the shorter diagonal.
  std::vector<std::array<int, 3>> cells;
  for (int r = 0; r < ny; ++r) {
    const auto& lo = row_ids[r];
    const auto& hi = row_ids[r + 1];
    size_t a = 0, b = 0;
    while (a + 1 < lo.size() || b + 1 < hi.size()) {
      bool advance_lo;
      if (a + 1 >= lo.size()) advance_lo = false;
      else if (b + 1 >= hi.size()) advance_lo = true;
      else  // the shorter of the two candidate diagonals (Delaunay in the strip)
        advance_lo = (nodes[lo[a + 1]] - nodes[hi[b]]).squaredNorm() <
                     (nodes[hi[b + 1]] - nodes[lo[a]]).squaredNorm();
      if (advance_lo) {
        cells.push_back({lo[a], lo[a + 1], hi[b]});
        ++a;
      } else {
        cells.push_back({lo[a], hi[b + 1], hi[b]});
        ++b;
      }
    }
  }
  std::vector<Mesh::Boundary> boundary;
  for (size_t k = 0; k + 1 < row_ids[0].size(); ++k)
    boundary.push_back({{row_ids[0][k], row_ids[0][k + 1]}, o.south});
  for (size_t k = 0; k + 1 < row_ids[ny].size(); ++k)
    boundary.push_back({{row_ids[ny][k], row_ids[ny][k + 1]}, o.north});
  for (int r = 0; r < ny; ++r) {
    boundary.push_back({{row_ids[r].front(), row_ids[r + 1].front()}, o.west});
    boundary.push_back({{row_ids[r].back(), row_ids[r + 1].back()}, o.east});
  }
  return Mesh::Build(std::move(nodes), std::move(cells), boundary);
}

}  // namespace rowflow
