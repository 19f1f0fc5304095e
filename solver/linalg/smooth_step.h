// The quintic smooth step S5(x) = x^3 (10 - 15 x + 6 x^2) on [0, 1], 0 below,
// 1 above: C2, for any scalar type (double, ceres::Jet). Used wherever a
// switch must stay differentiable: the stroke cycle's movement windows, the
// blade's immersion, the hull's wetted skin.
#pragma once

namespace rowflow {

template <typename T>
T SmoothStep5(const T& x) {
  if (x <= 0.0) return T(0.0);
  if (x >= 1.0) return T(1.0);
  return x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
}

}  // namespace rowflow
