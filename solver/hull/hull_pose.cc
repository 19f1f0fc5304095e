#include "solver/hull/hull_pose.h"

#include <cmath>

namespace rowflow {

namespace {
// The body-frame abscissa x_b under world point (x, y) and r_hat, its
// gradient there.
struct BodyPoint {
  double x_b = 0.0, r = 0.0;
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
};
BodyPoint SolveBodyPoint(const HullShape& shape, const HullPose& pose, double x_m, double y_m) {
  const double c = std::cos(pose.pitch_rad), s = std::sin(pose.pitch_rad);
  const double dx = x_m - pose.x_m, y_b = y_m - pose.y_m;
  BodyPoint b;
  b.x_b = dx / c;
  b.r = shape.Depth(b.x_b, y_b, &b.g);
  // x_b cos - r(x_b) sin = dx, to round-off: Newton steps (the slope comes
  // with r), or where the skin is steep (near the deck edge) the fixed point
  // x_b = (dx + r sin) / cos, a contraction by |dr/dx_b tan(phi)|; at most
  // six iterations.
  for (int it = 0; it < 6 && s != 0.0; ++it) {
    const double slope = c - b.g.x() * s;
    const double next =
        slope > 0.5 ? b.x_b - (b.x_b * c - b.r * s - dx) / slope : (dx + b.r * s) / c;
    const bool settled = std::abs(next - b.x_b) <= 1e-15 * (1.0 + std::abs(b.x_b));
    b.x_b = next;
    b.r = shape.Depth(b.x_b, y_b, &b.g);
    if (settled) break;
  }
  return b;
}

// Psi and its gradient from the body point under (x, y).
double PsiOf(const BodyPoint& b, const HullPose& pose, Eigen::Vector2d* gradient) {
  const double c = std::cos(pose.pitch_rad), s = std::sin(pose.pitch_rad);
  if (gradient) {
    const Eigen::Vector2d& g = b.g;
    const double denom = c - g.x() * s;
    const double dxb_dx = 1.0 / denom;
    const double dxb_dy = g.y() * s / denom;
    const double dpsi_dxb = s + g.x() * c;
    *gradient << dpsi_dxb * dxb_dx, dpsi_dxb * dxb_dy + g.y() * c;
  }
  return pose.z_m + b.x_b * s + b.r * c;
}
}  // namespace

double EvaluatePsi(const HullShape& shape, const HullPose& pose, double x_m, double y_m,
                   Eigen::Vector2d* gradient) {
  return PsiOf(SolveBodyPoint(shape, pose, x_m, y_m), pose, gradient);
}

PsiPoseDerivatives EvaluatePsiPoseDerivatives(const HullShape& shape, const HullPose& pose,
                                              double x_m, double y_m) {
  PsiPoseDerivatives out;
  const BodyPoint b = SolveBodyPoint(shape, pose, x_m, y_m);
  out.psi_m = PsiOf(b, pose, &out.gradient);
  const double c = std::cos(pose.pitch_rad), s = std::sin(pose.pitch_rad);
  const double d = c - b.g.x() * s, h = out.psi_m - pose.z_m;
  const double psi_x = out.gradient.x(), r_y = b.g.y();
  const Eigen::Vector2d gdx = shape.GradientDx(b.x_b, y_m - pose.y_m);  // (r_xx, r_yx)
  out.dpsi_dpose << -psi_x, 1.0, (x_m - pose.x_m) + psi_x * h;
  // dx_b / d(S_x, S_z, phi) = (-1, 0, h) / D.
  const Eigen::Vector3d dxb(-1.0 / d, 0.0, h / d);
  out.dgradient_dpose.row(0) = gdx.x() / (d * d) * dxb.transpose();
  out.dgradient_dpose(0, 2) += 1.0 + psi_x * psi_x;
  out.dgradient_dpose.row(1) = (gdx.y() / d + r_y * s * gdx.x() / (d * d)) * dxb.transpose();
  out.dgradient_dpose(1, 2) += r_y * psi_x / d;
  return out;
}

}  // namespace rowflow
