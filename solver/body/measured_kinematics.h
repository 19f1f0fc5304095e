// Measured rower kinematics (paper section 2.3, video-derived data) in place
// of the parametric StrokeCycle: the centres of mass of the 8 lumped body
// segments of one rower against stroke phase, read from a CSV file and
// interpolated by periodic cubic splines (C2, period 1, knots at the samples).
//
// CSV format: comma separated; lines starting with '#' and blank lines are
// skipped; the first other line is the header of column names, in any order,
// extra columns ignored. Required columns:
//   phase             cycle phase in [0, 1), 0 at the catch, strictly increasing
//   <s>_x_m, <s>_z_m  for each segment s in SegmentName order: head, trunk,
//                     upper_arms, forearms, hands, thighs, shanks, feet; the
//                     hands are also the oar handle.
// Positions are metres in the boat frame (stroke_cycle.h): x_b toward the bow
// relative to the rower's seat reference (the hip at mid seat travel; the
// caller adds RowerBody::seat_x_m), z_b above the hull's deck plane. At least
// 8 rows; phase 0 must be the catch (hands x within 5 % of the hands' travel
// of its minimum).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "solver/body/anthropometry.h"

namespace rowflow {

class MeasuredKinematics {
 public:
  // Throws std::invalid_argument naming the file (and the line and column
  // where there is one) for an unreadable file, a missing column, a
  // non-numeric or non-finite value, a phase outside [0, 1) or not strictly
  // increasing, fewer than 8 rows, no finish, or phase 0 not at the catch.
  explicit MeasuredKinematics(const std::string& path);

  // Segment centres of mass (x_b, z_b) in metres, by Segment, relative to the
  // seat reference, at a cycle phase (any real number, wrapped into [0, 1)).
  std::array<Eigen::Vector2d, kNumSegments> SegmentsAt(double phase) const;
  // Phase in [0, 1) of the largest (most bowward) hands x on the spline; the
  // drive is [0, finish_phase()).
  double finish_phase() const { return finish_phase_; }
  const std::string& source() const { return source_; }
  int num_samples() const { return static_cast<int>(phase_.size()); }

 private:
  // Spline of one series (column 2s: x_b of segment s, 2s + 1: z_b) at a
  // phase: the value in metres, or with derivative = 1 its slope in metres
  // per cycle.
  double Spline(int series, double phase, int derivative) const;
  // Phase in [0, 1) of the largest sign * Spline(series), sign = +1 or -1.
  double Extremum(int series, double sign) const;

  std::string source_;
  std::vector<double> phase_;    // knots in [0, 1), one per sample
  Eigen::MatrixXd value_m_;      // samples x 16 series, as read
  Eigen::MatrixXd curvature_m_;  // d2/dphase2 at the knots, metres per cycle^2
  double finish_phase_ = 0.0;
};

}  // namespace rowflow
