// The crew of a scull: rowers (body/stroke_cycle.h) with their sculls
// (body/oar.h). At any instant it gives the segments as point masses in the
// boat frame, the oar forces on boat and crew as a wrench, and each rower's
// mechanical power.
#pragma once

#include <memory>
#include <vector>

#include "solver/body/oar.h"
#include "solver/body/planar_body.h"
#include "solver/body/stroke_cycle.h"

namespace rowflow {

struct CrewOptions {
  StrokeCycleOptions stroke;
  RowerMounting mounting;
  OarOptions oars;
  std::vector<RowerBody> rowers;  // bow to stern, any number >= 0
  bool IsValid(std::string* error) const;
};

// Oar state of one rower (both sculls together) at one instant.
struct RowerOarState {
  double oar_angle_rad = 0.0;     // theta, negative toward the catch
  double handle_force_N = 0.0;    // per oar, normal to the shaft
  double power_W = 0.0;           // 2 F_h inboard dtheta/dt
  double propulsive_force_N = 0.0;// net oar force on boat + crew along x_b
  double blade_slip_m_s = 0.0;    // blade mode: |v| of the blade in the water
  // Blade mode: power dissipated in the water at both blades, -2 F . v >= 0
  // (the lift does no work). The oar is massless, so
  //   power_W = propulsive_force_N * U + blade_loss_W.
  double blade_loss_W = 0.0;
  // Force of both oars on the rower's hands along x_b (body axes), N.
  double hands_force_x_N = 0.0;
  double angle_of_attack_deg = 0.0;  // blade mode
};

struct CrewState {
  std::vector<PointMass> masses;      // all segments of all rowers, boat frame
  std::vector<RowerOarState> oars;    // per rower
  // Oar forces on pins and hands, body axes, moment about the reference
  // point (the world wrench needs the rotation by the pitch angle).
  Wrench oar_wrench_body;
};

class Crew {
 public:
  // Throws std::invalid_argument naming the option (or rower index) on bad
  // input, or when the hands leave the oar's reach.
  explicit Crew(const CrewOptions& options);
  // At time t_s; boat_speed_m_s (surge velocity through the water) matters
  // only in the blade mode.
  CrewState StateAt(double t_s, double boat_speed_m_s = 0.0) const;
  // The segments alone (StateAt(t).masses without the oars' work).
  std::vector<PointMass> MassesAt(double t_s) const;
  int num_rowers() const { return static_cast<int>(cycles_.size()); }
  double total_mass_kg() const;
  double period_s() const { return options_.stroke.period_s(); }
  // Peak handle force per oar (N) after any power scaling (prescribed mode).
  double peak_handle_force_N() const { return peak_force_N_; }
  const std::vector<double>& pin_x_m() const { return pin_x_m_; }
  const CrewOptions& options() const { return options_; }

 private:
  double OarAngle(int rower, const RowerPose& pose) const;
  // Mean power of rower 0 over one cycle per newton of peak force.
  double PowerPerPeakNewton() const;

  CrewOptions options_;
  std::vector<StrokeCycle> cycles_;
  HandleForceCurve curve_;
  std::vector<double> pin_x_m_;  // body-frame pin x per rower
  double peak_force_N_ = 0.0;
};

}  // namespace rowflow
