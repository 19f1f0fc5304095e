// The drive of an oar whose speed the water decides (oars.model =
// "dynamic"): the rower's handle force is given against drive progress, and
// the oar turns at the angular speed at which the water's force on the blade
// balances it about the pin.
//
// Horizontal plane of one (starboard) oar, boat axes (body/oar_blade.h):
// shaft along e_s = (-sin theta, cos theta), face normal n = (cos theta,
// sin theta). The blade, at outboard L_o from the pin, moves through still
// water at v = U e_x - L_o omega n for boat speed U and oar speed omega =
// dtheta/dt, so
//   v . n   = U cos(theta) - L_o omega   (the slip normal to the face),
//   v . e_s = -U sin(theta)              (along the shaft: omega has no part).
// The oar is a massless lever: with F_h the handle force per oar (normal to
// the shaft at inboard L_i) the blade's normal force is F . n = F_h L_i / L_o.
// With the law of body/oar_blade.h, F . n = 1/2 rho A w (c_D w^2 + 2 c_L
// v_s^2) / |v| for w = -(v . n) >= 0, strictly increasing in w whenever v_s
// != 0: one w, and so one omega = (U cos theta + w) / L_o, for every F_h >= 0.
// At F_h = 0 the blade moves with the water (w = 0); it never backs water.
//
// Power of a rower's n oars (n = 2 sculling, 1 sweep), exact for a massless
// lever whatever omega is:
//   handle power n F_h L_i omega = n F_x U (on boat and crew) + (-n F . v)
// with -n F . v >= 0 the blades' slip loss (the lift does no work). In the
// planar model the sideways forces cancel: between a sculler's two oars,
// and between the sides of a sweep crew.
#pragma once

#include <cmath>

#include "solver/body/oar.h"
#include "solver/body/oar_blade.h"
#include "solver/linalg/scalar.h"

namespace rowflow {

// Loads of one rower's oars at one state, or averaged over a step, in any
// scalar (double; ceres::Jet for the drive's derivatives).
template <typename T>
struct OarLoadsT {
  T handle_force_N{0.0};      // per oar, normal to the shaft
  T handle_power_W{0.0};      // all the rower's oars, n F_h L_i omega
  T blade_loss_W{0.0};        // all the blades, -n F . v >= 0
  T propulsive_force_N{0.0};  // n F_x: pins plus hands on boat + crew, along x_b
  T hands_force_x_N{0.0};     // on the rower's hands along x_b, -n F_h cos(theta)
  T blade_slip_m_s{0.0};      // |v| of the blade through the water
  T drive_fraction{0.0};      // share of the step the blade is in the water
  OarLoadsT& operator+=(const OarLoadsT& o) {
    handle_force_N += o.handle_force_N;
    handle_power_W += o.handle_power_W;
    blade_loss_W += o.blade_loss_W;
    propulsive_force_N += o.propulsive_force_N;
    hands_force_x_N += o.hands_force_x_N;
    blade_slip_m_s += o.blade_slip_m_s;
    drive_fraction += o.drive_fraction;
    return *this;
  }
  OarLoadsT Scaled(const T& s) const {
    OarLoadsT r = *this;
    r.handle_force_N *= s;
    r.handle_power_W *= s;
    r.blade_loss_W *= s;
    r.propulsive_force_N *= s;
    r.hands_force_x_N *= s;
    r.blade_slip_m_s *= s;
    r.drive_fraction *= s;
    return r;
  }
};
using OarLoads = OarLoadsT<double>;

class OarDrive {
 public:
  explicit OarDrive(const OarOptions& options) : options_(options) {}
  // Oar speed omega (rad/s) at which the blade balances handle force
  // `handle_force_N` per oar (<= 0 counts as 0) at angle theta and boat
  // speed U. Bracketed Newton on w to round-off.
  double BalancedSpeed(double theta_rad, double boat_speed_m_s, double handle_force_N) const;
  // The same in a derivative-carrying scalar (ceres::Jet): the value solved
  // as above, its derivatives by the implicit function theorem (one Newton
  // step in T at the solution).
  template <typename T>
  T BalancedSpeed(const T& theta_rad, const T& boat_speed_m_s, const T& handle_force_N) const;
  // Loads with the oar at theta turning at omega, boat speed U, the blade
  // immersed by `immersion` in [0, 1] (the force's factor; the handle force
  // is the blade's moment over L_i).
  template <typename T>
  OarLoadsT<T> Loads(const T& theta_rad, const T& omega_rad_s, const T& boat_speed_m_s,
                     const T& immersion) const;
  OarLoads Loads(double theta_rad, double omega_rad_s, double boat_speed_m_s,
                 double immersion = 1.0) const {
    return Loads<double>(theta_rad, omega_rad_s, boat_speed_m_s, immersion);
  }
  const OarOptions& options() const { return options_; }

 private:
  // The blade's normal slip w = -(v . n) >= 0 that balances the handle
  // force, and dG/dw there (G of BalancedSpeed's comment, per q).
  double Slip(double theta_rad, double boat_speed_m_s, double handle_force_N,
              double* slope) const;
  OarOptions options_;
};

template <typename T>
T OarDrive::BalancedSpeed(const T& theta, const T& u, const T& handle_force_N) const {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const OarOptions& o = options_;
  if (handle_force_N <= 0.0) return u * cos(theta) / o.outboard_m;
  double slope = 0;
  const double w0 = Slip(ValueOf(theta), ValueOf(u), ValueOf(handle_force_N), &slope);
  const BladeLaw& law = o.blade;
  const double q = 0.5 * law.density_kg_m3 * law.area_m2;
  const T target = handle_force_N * (o.inboard_m / o.outboard_m / q);
  const T vs2 = u * u * sin(theta) * sin(theta);
  const T g = w0 * (law.drag_coefficient * w0 * w0 + 2.0 * law.lift_coefficient * vs2) /
              sqrt(w0 * w0 + vs2);
  const T w = w0 + (target - g) / slope;
  return (u * cos(theta) + w) / o.outboard_m;
}

template <typename T>
OarLoadsT<T> OarDrive::Loads(const T& theta, const T& omega, const T& u, const T& immersion) const {
  using std::cos;
  using std::sin;
  const OarOptions& o = options_;
  const T c = cos(theta), s = sin(theta);
  const Eigen::Matrix<T, 2, 1> v(u - o.outboard_m * c * omega, -o.outboard_m * s * omega);
  const Eigen::Matrix<T, 2, 1> f = BladeForceLaw<T>(
      T(o.blade.area_m2), T(o.blade.lift_coefficient), T(o.blade.drag_coefficient),
      o.blade.density_kg_m3, theta, v, immersion);
  const double n = o.oars_per_rower();
  OarLoadsT<T> l;
  l.handle_force_N = f.dot(Eigen::Matrix<T, 2, 1>(c, s)) * o.outboard_m / o.inboard_m;
  l.handle_power_W = n * l.handle_force_N * o.inboard_m * omega;
  l.blade_loss_W = -n * f.dot(v);
  l.propulsive_force_N = n * f.x();
  l.hands_force_x_N = -n * l.handle_force_N * c;
  l.blade_slip_m_s = immersion > 0.0 ? T(v.norm()) : T(0.0);
  l.drive_fraction = T(1.0);
  return l;
}

}  // namespace rowflow
