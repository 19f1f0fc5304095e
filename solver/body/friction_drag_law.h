// The blended friction line of body/friction_drag.h written once for any
// scalar type: double for the drag, ceres::Jet for its exact derivatives in
// the speed, the hull's wetted area and length, and the calibration
// constants a, b and k (ComputeFrictionDrag, DifferentiateFrictionDrag).
#pragma once

#include <algorithm>
#include <cmath>

#include "solver/body/friction_drag.h"

namespace rowflow {

// C_f(Re) for ITTC constants a, b (the other options from `o`).
template <typename T>
T FrictionCoefficientLaw(const FrictionDragOptions& o, const T& a, const T& b, const T& re_in) {
  using std::log;
  using std::sqrt;
  const T re = re_in < T(1e-12) ? T(1e-12) : re_in;
  const T lam = o.laminar_coefficient / sqrt(re);
  const T x = log(re) / std::log(10.0) - b;  // decades above the singularity
  const T s = (x - o.blend_start_decades) / (o.blend_end_decades - o.blend_start_decades);
  if (s <= T(0.0)) return lam;
  const T turb = a / (x * x);
  if (s >= T(1.0)) return turb;
  const T w = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
  return w * turb + (1.0 - w) * lam;
}

// D = 1/2 rho (1 + k) C_f(|U| L / nu) S U |U|, with the sign of U.
template <typename T>
T FrictionDragLaw(const FrictionDragOptions& o, const T& a, const T& b, const T& k,
                  double density_kg_m3, const T& length_m, const T& area_m2, const T& u) {
  using std::abs;
  const T speed = abs(u);
  if (speed == T(0.0)) return T(0.0);
  const T re = speed * length_m / o.kinematic_viscosity_m2_s;
  return 0.5 * density_kg_m3 * (1.0 + k) * area_m2 * FrictionCoefficientLaw(o, a, b, re) * u * speed;
}

}  // namespace rowflow
