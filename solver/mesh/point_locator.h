// Point location by walking across the triangulation (used by the
// semi-Lagrangian back-tracking, probes and the wake analysis).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "solver/mesh/mesh.h"

namespace rowflow {

class PointLocator {
 public:
  explicit PointLocator(const Mesh& mesh);

  // Barycentric coordinates of p in cell i (they sum to one).
  Eigen::Vector3d Barycentric(int cell, const Eigen::Vector2d& p) const;
  // Its derivative: rows are the gradients of the second and third
  // coordinates (1/m); the first's is minus their sum.
  const Eigen::Matrix2d& BarycentricGradient(int cell) const { return inverse_[cell]; }

  struct Walk {
    int cell = -1;             // cell reached (the last one inside)
    bool inside = false;       // p lies in `cell`
    int exit_edge = -1;        // when !inside: the boundary edge the walk left by
  };
  // Walks from `start_cell` toward p, at most max_steps cells.
  Walk Locate(int start_cell, const Eigen::Vector2d& p, int max_steps = 100000) const;
  // Locates p from a coarse guess (nearest cell centroid on a bucket grid).
  Walk LocateFromScratch(const Eigen::Vector2d& p) const;

 private:
  const Mesh& mesh_;
  std::vector<Eigen::Matrix2d> inverse_;  // per cell: maps p - node0 to (l1, l2)
  // Bucket grid of cell centroids for LocateFromScratch.
  Eigen::Vector2d grid_origin_;
  double grid_step_m_ = 1.0;
  int grid_nx_ = 1, grid_ny_ = 1;
  std::vector<int> grid_cell_;
};

}  // namespace rowflow
