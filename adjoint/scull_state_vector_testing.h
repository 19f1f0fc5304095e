// Test helpers: a ScullState's differentiable part as a ScullStateVector,
// and a state moved along one, for the step tests' differences.
#pragma once

#include <random>

#include "adjoint/crew_drive_linearization.h"
#include "adjoint/scull_step_linearization.h"

namespace rowflow::adjoint {

// drive (optional): the dynamic oars' drive state joins the vector.
inline ScullStateVector StateVectorOf(const ScullState& s,
                                      const CrewDriveLinearization* drive = nullptr) {
  ScullStateVector v;
  v.q_old = s.q_old;
  v.q = s.q;
  v.flow_wrench << s.flow_wrench.force_N, s.flow_wrench.moment_Nm;
  v.flow_wrench_old << s.flow_wrench_old.force_N, s.flow_wrench_old.moment_Nm;
  v.wetted_area_m2 = s.wetted_area_m2;
  v.frame_velocity_m_s = s.frame_velocity_m_s;
  v.u_m_s = s.flow.u_m_s;
  v.head_m = s.flow.head_m;
  v.eta_m = s.flow.eta_m;
  if (s.flow.q_m2_s2.size()) v.w_m_s = s.flow.w_m_s;  // prognostic with the correction only
  if (drive) v.crew_drive = drive->Values(s.crew_drive);
  return v;
}

inline ScullState MovedAlong(const ScullState& s, const ScullStateVector& d, double e,
                             const CrewDriveLinearization* drive = nullptr) {
  ScullState r = s;
  r.q_old += e * d.q_old;
  r.q += e * d.q;
  r.flow_wrench.force_N += e * d.flow_wrench.head<2>();
  r.flow_wrench.moment_Nm += e * d.flow_wrench[2];
  r.flow_wrench_old.force_N += e * d.flow_wrench_old.head<2>();
  r.flow_wrench_old.moment_Nm += e * d.flow_wrench_old[2];
  r.wetted_area_m2 += e * d.wetted_area_m2;
  r.frame_velocity_m_s += e * d.frame_velocity_m_s;
  if (d.u_m_s.size()) r.flow.u_m_s += e * d.u_m_s;
  if (d.head_m.size()) r.flow.head_m += e * d.head_m;
  if (d.eta_m.size()) r.flow.eta_m += e * d.eta_m;
  if (d.w_m_s.size()) r.flow.w_m_s += e * d.w_m_s;
  if (drive && d.crew_drive.size())
    r.crew_drive = drive->WithValues(s.crew_drive, drive->Values(s.crew_drive) + e * d.crew_drive);
  return r;
}

// Each coefficient of x uniform in +-scale.
template <typename V>
void FillUniform(double scale, std::mt19937* rng, V* x) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (Eigen::Index i = 0; i < x->size(); ++i) x->data()[i] = scale * uni(*rng);
}

// A state direction for difference tests, shaped like `zero`: positions
// +-1 mm (pitch +-0.1 mrad), wrenches +-20 N, velocities +-1 cm/s, levels
// +-1 mm (the crew's drive state left zero).
inline ScullStateVector RandomStateDirection(const ScullStateVector& zero, std::mt19937* rng) {
  auto fill = [&](auto& x, double scale) { FillUniform(scale, rng, &x); };
  ScullStateVector d = zero;
  fill(d.q_old, 1e-3);
  fill(d.q, 1e-3);
  d.q_old[2] *= 0.1;
  d.q[2] *= 0.1;
  fill(d.flow_wrench, 20.0);
  fill(d.flow_wrench_old, 20.0);
  d.wetted_area_m2 = 0.05;
  d.frame_velocity_m_s = 0.02;
  fill(d.u_m_s, 0.01);
  fill(d.head_m, 1e-3);
  fill(d.eta_m, 1e-3);
  fill(d.w_m_s, 1e-3);
  return d;
}

// An adjoint seed for dot-product tests, shaped like `zero` (lin.Zero()):
// each group uniform in +-its scale (the crew's drive state left zero).
inline ScullStateVector RandomAdjointSeed(const ScullStateVector& zero, std::mt19937* rng) {
  auto fill = [&](auto& x, double scale) { FillUniform(scale, rng, &x); };
  ScullStateVector w = zero;
  fill(w.q_old, 1.0);
  fill(w.q, 1.0);
  fill(w.flow_wrench, 1e-3);
  fill(w.flow_wrench_old, 1e-3);
  w.wetted_area_m2 = 0.3;
  w.frame_velocity_m_s = 0.7;
  fill(w.u_m_s, 1e-2);
  fill(w.head_m, 1e-2);
  fill(w.eta_m, 1e-2);
  fill(w.w_m_s, 1e-2);
  return w;
}

}  // namespace rowflow::adjoint
