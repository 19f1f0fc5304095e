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

#include "solver/body/oar.h"

namespace rowflow {

// Loads of one rower's oars at one state, or averaged over a step.
struct OarLoads {
  double handle_force_N = 0.0;      // per oar, normal to the shaft
  double handle_power_W = 0.0;      // all the rower's oars, n F_h L_i omega
  double blade_loss_W = 0.0;        // all the blades, -n F . v >= 0
  double propulsive_force_N = 0.0;  // n F_x: pins plus hands on boat + crew, along x_b
  double hands_force_x_N = 0.0;     // on the rower's hands along x_b, -n F_h cos(theta)
  double blade_slip_m_s = 0.0;      // |v| of the blade through the water
  double drive_fraction = 0.0;      // share of the step the blade is in the water
  OarLoads& operator+=(const OarLoads& o);
  OarLoads Scaled(double s) const;
};

class OarDrive {
 public:
  explicit OarDrive(const OarOptions& options) : options_(options) {}
  // Oar speed omega (rad/s) at which the blade balances handle force
  // `handle_force_N` per oar (<= 0 counts as 0) at angle theta and boat
  // speed U. Bracketed Newton on w to round-off.
  double BalancedSpeed(double theta_rad, double boat_speed_m_s, double handle_force_N) const;
  // Loads with the oar at theta turning at omega, boat speed U, the blade
  // immersed by `immersion` in [0, 1] (the force's factor; the handle force
  // is the blade's moment over L_i).
  OarLoads Loads(double theta_rad, double omega_rad_s, double boat_speed_m_s,
                 double immersion = 1.0) const;
  const OarOptions& options() const { return options_; }

 private:
  OarOptions options_;
};

}  // namespace rowflow
