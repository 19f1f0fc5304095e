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
#include <algorithm>
#include <cmath>
#include <array>
#include <string>
#include <vector>

#include "solver/body/anthropometry.h"
#include "solver/linalg/scalar.h"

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
  // Any scalar (double, ceres::Jet: derivatives in the phase).
  template <typename T>
  std::array<Eigen::Matrix<T, 2, 1>, kNumSegments> SegmentsAt(const T& phase) const {
    std::array<Eigen::Matrix<T, 2, 1>, kNumSegments> segments_m;
    for (int s = 0; s < kNumSegments; ++s)
      segments_m[s] = {Spline(2 * s, phase, 0), Spline(2 * s + 1, phase, 0)};
    return segments_m;
  }
  // Phase in [0, 1) of the largest (most bowward) hands x on the spline; the
  // drive is [0, finish_phase()).
  double finish_phase() const { return finish_phase_; }
  const std::string& source() const { return source_; }
  int num_samples() const { return static_cast<int>(phase_.size()); }

 private:
  // Spline of one series (column 2s: x_b of segment s, 2s + 1: z_b) at a
  // phase: the value in metres, or with derivative = 1 its slope in metres
  // per cycle.
  template <typename T>
  T Spline(int series, const T& phase, int derivative) const {
    using std::floor;
    const int n = num_samples();
    T p = phase - floor(phase);
    if (p < phase_[0]) p += 1;
    const double pv = ValueOf(p);
    const int i =
        static_cast<int>(std::upper_bound(phase_.begin(), phase_.end(), pv) - phase_.begin()) - 1;
    const int next = (i + 1) % n;
    const double h = (i == n - 1 ? phase_[0] + 1 : phase_[next]) - phase_[i];
    const T b = (p - phase_[i]) / h, a = 1.0 - b;
    const double y0 = value_m_(i, series), y1 = value_m_(next, series);
    const double m0 = curvature_m_(i, series), m1 = curvature_m_(next, series);
    if (derivative == 0)
      return a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
    return (y1 - y0) / h + ((3.0 * b * b - 1.0) * m1 - (3.0 * a * a - 1.0) * m0) * h / 6.0;
  }
  // Phase in [0, 1) of the largest sign * Spline(series), sign = +1 or -1.
  double Extremum(int series, double sign) const;

  std::string source_;
  std::vector<double> phase_;    // knots in [0, 1), one per sample
  Eigen::MatrixXd value_m_;      // samples x 16 series, as read
  Eigen::MatrixXd curvature_m_;  // d2/dphase2 at the knots, metres per cycle^2
  double finish_phase_ = 0.0;
};

}  // namespace rowflow
