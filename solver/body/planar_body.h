// The scull as a rigid body in its vertical symmetry plane, paper eq. (17):
// generalized coordinates q = (S_x, S_z, phi) of the hull's reference point
// (hull/hull_pose.h: x forward, z up, pitch bow-up), the boat's own mass and
// inertia, and the crew as point masses m_ij at prescribed body-frame
// positions g_ij(t).
//
// Eq. (17) is discretized in momentum form (a variational, three-level
// scheme): with P_k = (S_x, S_z) + R(phi) g_k the world position of mass k,
//   sum_k m_k (P_k^{n+1} - 2 P_k^n + P_k^{n-1})                  = dt^2 F
//   sum_k m_k [(P_k^n - O) x (P_k^{n+1} - O)
//              - (P_k^{n-1} - O) x (P_k^n - O)]
//     + I_yy (phi^{n+1} - 2 phi^n + phi^{n-1})                   = dt^2 M_O
// with O = the reference point at t^n (so that the moment of forces acting
// at t^n is the moment about the reference point) and a x b = a_x b_z -
// a_z b_x. The left sides are the changes of discrete linear and angular
// momentum, so with no external force the centre of mass of boat plus crew
// stays fixed to round-off whatever the crew does (the terms of eq. 17 in
// g'' and g' are these second differences). Forces are split into
//   explicit at t^n   gravity (inside), oars, air drag, and the flow
//                     wrench's (1 - theta_b) part;
//   implicit          callbacks of position (hydrostatic restoring of the
//                     surge-only mode) and of the central velocity (damping,
//                     friction drag), and the flow wrench's theta_b part,
//                     solved with the elevation (contact/body_coupling.h).
// Degrees of freedom can be held fixed (the paper's sinking and pitching
// tests); their rows become q_j^{n+1} = prescribed.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

namespace rowflow {

// World force (N) and moment about a stated reference point (N m, bow-up).
// T: double, or a ceres::Jet where the gradients differentiate it.
template <typename T>
struct WrenchT {
  Eigen::Matrix<T, 2, 1> force_N = Eigen::Matrix<T, 2, 1>::Zero();  // (x, z)
  T moment_Nm{0.0};
  WrenchT& operator+=(const WrenchT& o) {
    force_N += o.force_N;
    moment_Nm += o.moment_Nm;
    return *this;
  }
};
using Wrench = WrenchT<double>;

template <typename T>
struct PointMassT {
  T mass_kg{0.0};
  Eigen::Matrix<T, 2, 1> position_m = Eigen::Matrix<T, 2, 1>::Zero();  // body frame (x_b, z_b)
};
using PointMass = PointMassT<double>;

struct BoatMassProperties {
  double mass_kg = 400.0;  // the boat alone (paper table 4.1: 400 kg)
  Eigen::Vector2d center_of_mass_m = Eigen::Vector2d::Zero();  // body frame
  double pitch_inertia_kg_m2 = 930.0;  // about its own centre of mass (table 4.1)
  bool IsValid(std::string* error) const;
};

struct PlanarBodyOptions {
  bool surge_free = true, heave_free = true, pitch_free = true;
  // Weight theta_b of the implicit flow wrench: W = theta_b W^{n+1} +
  // (1 - 2 theta_b) W^n + theta_b W^{n-1}. 1/4 is the average-acceleration
  // (Newmark) rule: unconditionally stable for a linear stiffness and without
  // numerical damping.
  double implicit_weight = 0.25;
  double gravity_m_s2 = 9.81;
  int max_newton_iterations = 20;
  double newton_tolerance = 1e-12;  // on the update, relative to 1 m / 1 rad
  bool IsValid(std::string* error) const;
};

// Everything one step n -> n+1 needs besides the body's constants.
struct BodyStepInput {
  double dt_s = 0.0;
  Eigen::Vector3d q_old = Eigen::Vector3d::Zero();  // q^{n-1}
  Eigen::Vector3d q = Eigen::Vector3d::Zero();      // q^n
  Eigen::Vector3d q_fixed = Eigen::Vector3d::Zero();// q^{n+1} of the fixed DOFs
  // Moving masses (the crew) at t^{n-1}, t^n, t^{n+1}, same order and masses.
  const std::vector<PointMass>* crew_old = nullptr;
  const std::vector<PointMass>* crew = nullptr;
  const std::vector<PointMass>* crew_new = nullptr;
  Wrench explicit_wrench;  // at t^n, moment about the reference point at t^n, gravity excluded
  // Optional forces implicit in q^{n+1}:
  // a position-dependent wrench (e.g. hydrostatic restoring; moment about the
  // reference point of its argument), weighted theta_b, 1 - 2 theta_b,
  // theta_b over q^{n+1}, q^n, q^{n-1} like the flow wrench;
  std::function<Wrench(const Eigen::Vector3d& q)> position_wrench;
  // a velocity-dependent wrench (damping, friction drag) at t^n with the
  // central velocity (q^{n+1} - q^{n-1}) / (2 dt) (moment about the
  // reference point at t^n).
  std::function<Wrench(const Eigen::Vector3d& q, const Eigen::Vector3d& v)> velocity_wrench;
  // A crew whose motion responds to the boat's (dynamic oars,
  // body/crew_drive.h): for a candidate q^{n+1}, its segments at t^{n+1}
  // (replacing crew_new) and the part of the wrench at t^n that depends on
  // it (moment about the reference point at t^n).
  std::function<void(const Eigen::Vector3d& q_new, std::vector<PointMass>* crew_new, Wrench* wrench)>
      crew_response;
  // Optional: when the response depends on q^{n+1} only through one scalar
  // s(q^{n+1}) (the pins' speed of the step), its gradient ds/dq^{n+1}; the
  // Jacobian then differences the response once, along the surge.
  std::function<Eigen::Vector3d(const Eigen::Vector3d& q_new)> crew_response_gradient;
};

struct BodyStepSummary {
  bool converged = false;
  int newton_iterations = 0;
  double residual = 0.0;  // max |R| after the last update (kg m, kg m^2)
  std::string message;
};

class PlanarBody {
 public:
  PlanarBody(const BoatMassProperties& boat, std::vector<PointMass> fixed_masses,
             const PlanarBodyOptions& options);

  // Solves the momentum equations for q^{n+1} with the implicit callback.
  BodyStepSummary Solve(const BodyStepInput& in, Eigen::Vector3d* q_new) const;

  // Residual R(q^{n+1}) (rows: x momentum, z momentum, angular momentum
  // about O; units kg m, kg m^2) and its Jacobian dR/dq^{n+1}, including the
  // implicit callbacks and the crew's response (by central differences)
  // but not the implicit flow wrench. Fixed DOFs have rows q_j - q_fixed_j.
  void Residual(const BodyStepInput& in, const Eigen::Vector3d& q_new, Eigen::Vector3d* r,
                Eigen::Matrix3d* jacobian) const;

  double total_mass_kg(const std::vector<PointMass>& crew) const;
  // World centre of mass of boat, fixed masses and crew at pose q.
  Eigen::Vector2d CenterOfMass(const Eigen::Vector3d& q, const std::vector<PointMass>& crew) const;
  const PlanarBodyOptions& options() const { return options_; }
  const BoatMassProperties& boat() const { return boat_; }
  // All masses (boat centre of mass, fixed masses, then `crew`) as body-frame
  // points, the order body/momentum_residual.h takes them in.
  void Gather(const std::vector<PointMass>& crew, std::vector<PointMass>* all) const;
  bool dof_free(int j) const { return free_[j]; }
  int num_free_dofs() const { return free_[0] + free_[1] + free_[2]; }

 private:

  BoatMassProperties boat_;
  std::vector<PointMass> fixed_masses_;
  PlanarBodyOptions options_;
  bool free_[3];
};

// World position of body point p at pose q, and d/dphi of it.
Eigen::Vector2d BodyToWorld(const Eigen::Vector3d& q, const Eigen::Vector2d& p);
inline double Cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}
template <typename T>
T Cross2(const Eigen::Matrix<T, 2, 1>& a, const Eigen::Matrix<T, 2, 1>& b) {
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace rowflow
