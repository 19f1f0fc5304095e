// The crew of a scull: rowers (body/stroke_cycle.h) with their sculls
// (body/oar.h). At any instant it gives the segments as point masses in the
// boat frame, the oar forces on boat and crew as a wrench, and each rower's
// mechanical power.
//
// Written once for any scalar T: double in the forward model, a ceres::Jet
// where the gradients differentiate the crew in its registry parameters
// (adjoint/crew_linearization.h); the blade oar model is double only.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "solver/body/oar.h"
#include "solver/body/planar_body.h"
#include "solver/body/stroke_cycle.h"

namespace rowflow {

template <typename T>
struct CrewOptionsT {
  StrokeCycleOptionsT<T> stroke;
  RowerMounting mounting;
  OarOptions oars;
  std::vector<RowerBodyT<T>> rowers;  // bow to stern, any number >= 0
  // oars.force_peak_fraction in scalar T, to carry its derivatives (the
  // crew's linearization sets it); empty: oars' value. Not cast.
  std::optional<T> force_peak_fraction;
  bool IsValid(std::string* error) const;  // double only
  template <typename U>
  CrewOptionsT<U> Cast() const {
    CrewOptionsT<U> o;
    o.stroke = stroke.template Cast<U>();
    o.mounting = mounting;
    o.oars = oars;
    for (const auto& r : rowers) o.rowers.push_back(r.template Cast<U>());
    return o;
  }
};
using CrewOptions = CrewOptionsT<double>;
template <>
bool CrewOptionsT<double>::IsValid(std::string* error) const;

// Oar state of one rower (both sculls together) at one instant.
template <typename T>
struct RowerOarStateT {
  T oar_angle_rad{0.0};     // theta, negative toward the catch
  T handle_force_N{0.0};    // per oar, normal to the shaft
  T power_W{0.0};           // 2 F_h inboard dtheta/dt
  T propulsive_force_N{0.0};// net oar force on boat + crew along x_b
  T blade_slip_m_s{0.0};    // blade mode: |v| of the blade in the water
  // Blade mode: power dissipated in the water at both blades, -2 F . v >= 0
  // (the lift does no work). The oar is massless, so
  //   power_W = propulsive_force_N * U + blade_loss_W.
  T blade_loss_W{0.0};
  // Force of both oars on the rower's hands along x_b (body axes), N.
  T hands_force_x_N{0.0};
  T angle_of_attack_deg{0.0};  // blade mode
};
using RowerOarState = RowerOarStateT<double>;

template <typename T>
struct CrewStateT {
  std::vector<PointMassT<T>> masses;    // all segments of all rowers, boat frame
  std::vector<RowerOarStateT<T>> oars;  // per rower
  // Oar forces on pins and hands, body axes, moment about the reference
  // point (the world wrench needs the rotation by the pitch angle).
  WrenchT<T> oar_wrench_body;
};
using CrewState = CrewStateT<double>;

template <typename T>
class CrewT {
 public:
  // Throws std::invalid_argument naming the option (or rower index) on bad
  // input, or when the hands leave the oar's reach (checks for T = double).
  explicit CrewT(const CrewOptionsT<T>& options);
  // At time t_s; boat_speed_m_s (surge velocity through the water) matters
  // only in the blade mode.
  CrewStateT<T> StateAt(double t_s, double boat_speed_m_s = 0.0) const;
  // The segments alone (StateAt(t).masses without the oars' work).
  std::vector<PointMassT<T>> MassesAt(double t_s) const;
  int num_rowers() const { return static_cast<int>(cycles_.size()); }
  T total_mass_kg() const;
  double period_s() const { return options_.stroke.period_s(); }
  // Peak handle force per oar (N) after any power scaling (prescribed mode).
  T peak_handle_force_N() const { return peak_force_N_; }
  // The builtin handle-force curve's exponent (HandleForceCurve::ExponentFor
  // of the force peak fraction).
  const T& force_exponent() const { return force_exponent_; }
  const std::vector<T>& pin_x_m() const { return pin_x_m_; }
  const StrokeCycleT<T>& cycle(int rower) const { return cycles_[rower]; }
  const CrewOptionsT<T>& options() const { return options_; }

 private:
  T OarAngle(int rower, const RowerPoseT<T>& pose) const;
  // Mean power of rower 0 over one cycle per newton of peak force.
  T PowerPerPeakNewton() const;

  CrewOptionsT<T> options_;
  std::vector<StrokeCycleT<T>> cycles_;
  HandleForceCurve curve_;
  std::vector<T> pin_x_m_;  // body-frame pin x per rower
  T peak_force_N_{0.0};
  T force_exponent_{0.0};
};
using Crew = CrewT<double>;

}  // namespace rowflow

#include "solver/body/crew_impl.h"
