// Subgrid samples of the constraint surface Psi (paper eq. 1, section 3) in
// the cells the hull can touch. Each such cell carries Q = r^2 samples at the
// centroids of its r x r barycentric sub-triangles (equal weights A_i / Q);
// Q = 1 is the plain P0 constraint eta_i <= Psi(centroid_i). The water volume
// of cell i is then V_i(H) = A_i (h + mean_q min(H_i, Psi_iq)), concave and
// piecewise linear in the head H_i (the hull constraint in volume form).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "solver/hull/hull_pose.h"
#include "solver/mesh/mesh.h"

namespace rowflow {

struct HullSamples {
  int samples_per_cell = 1;             // Q
  std::vector<int> cells;               // cells with samples, ascending
  std::vector<int> slot_of_cell;        // per mesh cell: index into `cells`, or -1
  std::vector<double> psi_m;            // Q per listed cell: Psi at the sample
  std::vector<Eigen::Vector2d> grad_psi;// Q per listed cell: (dPsi/dx, dPsi/dy)
  std::vector<Eigen::Vector2d> points_m;// Q per listed cell: sample position

  bool empty() const { return cells.empty(); }
  // Mean water surface of cell `slot` for head H: mean_q min(H, Psi_q).
  double MeanSurface(int slot, double head_m) const;
};

// Sub-triangle centroids in barycentric coordinates for refinement r
// (r^2 points, equal weights).
std::vector<Eigen::Vector3d> SubgridBarycentres(int refinement);

// Samples Psi for `shape` at `pose` in every cell whose bounding box meets the
// hull footprint (with a margin of one sample spacing), refinement r.
void SampleHull(const Mesh& mesh, const HullShape& shape, const HullPose& pose,
                int refinement, HullSamples* samples);
// Psi and its gradient at the samples' points for another pose (the cells
// and points stay those of the pose they were chosen for).
void ResampleHull(const HullShape& shape, const HullPose& pose, HullSamples* samples);

}  // namespace rowflow
