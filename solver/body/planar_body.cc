#include "solver/body/planar_body.h"

#include <ceres/jet.h>

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

#include "solver/body/momentum_residual.h"

namespace rowflow {

bool BoatMassProperties::IsValid(std::string* error) const {
  if (!(mass_kg > 0 && mass_kg < 1e5)) {
    *error = fmt::format("boat.mass_kg = {}: allowed (0, 1e5)", mass_kg);
    return false;
  }
  if (!(pitch_inertia_kg_m2 >= 0 && pitch_inertia_kg_m2 < 1e7)) {
    *error = fmt::format("boat.pitch_inertia_kg_m2 = {}: allowed [0, 1e7)", pitch_inertia_kg_m2);
    return false;
  }
  return true;
}

bool PlanarBodyOptions::IsValid(std::string* error) const {
  if (!(implicit_weight >= 0.25 && implicit_weight <= 0.5)) {
    *error = fmt::format("dynamics.implicit_weight = {}: allowed [0.25, 0.5]", implicit_weight);
    return false;
  }
  if (!(gravity_m_s2 > 0)) {
    *error = fmt::format("gravity = {}: must be > 0", gravity_m_s2);
    return false;
  }
  if (max_newton_iterations < 1 || !(newton_tolerance > 0)) {
    *error = "dynamics: max_newton_iterations >= 1 and newton_tolerance > 0 required";
    return false;
  }
  return true;
}

Eigen::Vector2d BodyToWorld(const Eigen::Vector3d& q, const Eigen::Vector2d& p) {
  return BodyPointToWorld<double>(q, p);
}

PlanarBody::PlanarBody(const BoatMassProperties& boat, std::vector<PointMass> fixed,
                       const PlanarBodyOptions& options)
    : boat_(boat), fixed_masses_(std::move(fixed)), options_(options) {
  std::string error;
  if (!boat.IsValid(&error) || !options.IsValid(&error)) throw std::invalid_argument(error);
  free_[0] = options.surge_free;
  free_[1] = options.heave_free;
  free_[2] = options.pitch_free;
}

void PlanarBody::Gather(const std::vector<PointMass>& crew, std::vector<PointMass>* all) const {
  all->clear();
  all->push_back({boat_.mass_kg, boat_.center_of_mass_m});
  all->insert(all->end(), fixed_masses_.begin(), fixed_masses_.end());
  all->insert(all->end(), crew.begin(), crew.end());
}

double PlanarBody::total_mass_kg(const std::vector<PointMass>& crew) const {
  double m = boat_.mass_kg;
  for (const auto& p : fixed_masses_) m += p.mass_kg;
  for (const auto& p : crew) m += p.mass_kg;
  return m;
}

Eigen::Vector2d PlanarBody::CenterOfMass(const Eigen::Vector3d& q,
                                         const std::vector<PointMass>& crew) const {
  std::vector<PointMass> all;
  Gather(crew, &all);
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  double m = 0;
  for (const auto& p : all) {
    s += p.mass_kg * BodyToWorld(q, p.position_m);
    m += p.mass_kg;
  }
  return s / m;
}

void PlanarBody::Residual(const BodyStepInput& in, const Eigen::Vector3d& qn1, Eigen::Vector3d* r,
                          Eigen::Matrix3d* jac) const {
  std::vector<PointMass> a0, a1, a2;  // t^{n-1}, t^n, t^{n+1}
  Gather(*in.crew_old, &a0);
  Gather(*in.crew, &a1);
  std::vector<PointMass> responded;
  Wrench response;
  if (in.crew_response) in.crew_response(qn1, &responded, &response);
  Gather(in.crew_response ? responded : *in.crew_new, &a2);
  const Eigen::Vector2d o(in.q[0], in.q[1]);
  const double dt2 = in.dt_s * in.dt_s;
  // Implicit forces as (F_x, F_z, M_O) for a candidate q^{n+1}.
  const double tb = options_.implicit_weight;
  auto about_o = [&](const Wrench& wi, const Eigen::Vector3d& ref) {
    const Eigen::Vector2d arm = Eigen::Vector2d(ref[0], ref[1]) - o;
    return Eigen::Vector3d(wi.force_N.x(), wi.force_N.y(), wi.moment_Nm + Cross2(arm, wi.force_N));
  };
  Eigen::Vector3d known = Eigen::Vector3d::Zero();
  if (in.position_wrench)
    known = (1 - 2 * tb) * about_o(in.position_wrench(in.q), in.q) +
            tb * about_o(in.position_wrench(in.q_old), in.q_old);
  auto implicit = [&](const Eigen::Vector3d& qq) {
    Eigen::Vector3d f = known;
    if (in.position_wrench) f += tb * about_o(in.position_wrench(qq), qq);
    if (in.velocity_wrench)
      f += about_o(in.velocity_wrench(in.q, (qq - in.q_old) / (2 * in.dt_s)), in.q);
    return f;
  };
  const Eigen::Vector3d w_explicit(in.explicit_wrench.force_N.x(), in.explicit_wrench.force_N.y(),
                                   in.explicit_wrench.moment_Nm);
  const Eigen::Vector3d w_response(response.force_N.x(), response.force_N.y(), response.moment_Nm);
  const bool has_implicit = in.position_wrench || in.velocity_wrench;
  const Eigen::Vector3d w_fixed = w_explicit + (has_implicit ? implicit(qn1) : Eigen::Vector3d::Zero());
  const Eigen::Vector3d wrench = w_fixed + w_response;
  *r = MomentumResidual<double>(boat_.pitch_inertia_kg_m2, in.dt_s, options_.gravity_m_s2, a0, a1,
                                a2, in.q_old, in.q, qn1, wrench);
  Eigen::Matrix3d j = Eigen::Matrix3d::Zero();
  if (jac) {
    // The inertial part exactly (forward-mode derivatives in q^{n+1}); the
    // implicit callbacks by central differences.
    using Jet = ceres::Jet<double, 3>;
    Eigen::Matrix<Jet, 3, 1> qj, qo, qc, wj;
    for (int c = 0; c < 3; ++c) {
      qj[c] = Jet(qn1[c], c);
      qo[c] = Jet(in.q_old[c]);
      qc[c] = Jet(in.q[c]);
      wj[c] = Jet(wrench[c]);
    }
    const Eigen::Matrix<Jet, 3, 1> rj = MomentumResidual<Jet>(
        boat_.pitch_inertia_kg_m2, in.dt_s, options_.gravity_m_s2, a0, a1, a2, qo, qc, qj, wj);
    for (int row = 0; row < 3; ++row) j.row(row) = rj[row].v.transpose();
    if (has_implicit)
      for (int c = 0; c < 3; ++c) {
        const double h = 1e-7;
        Eigen::Vector3d qp = qn1, qm = qn1;
        qp[c] += h;
        qm[c] -= h;
        j.col(c) -= dt2 * (implicit(qp) - implicit(qm)) / (2 * h);
      }
    // Through the crew: its segments at t^{n+1} and its wrench, by central
    // differences (once along the surge when the response's gradient is
    // known, then by the chain rule).
    const Eigen::Vector3d g_response =
        in.crew_response_gradient ? in.crew_response_gradient(qn1) : Eigen::Vector3d::Zero();
    const bool chain = in.crew_response_gradient && free_[0] && g_response[0] != 0.0;
    if (in.crew_response)
      for (int col = 0; col < 3; ++col) {
      if (!free_[col] || (chain && col > 0)) continue;
      const double h = 1e-7;
      Eigen::Vector3d r_side[2];
      for (int side = 0; side < 2; ++side) {
        Eigen::Vector3d qs = qn1;
        qs[col] += side ? -h : h;
        std::vector<PointMass> c, as;
        Wrench w;
        in.crew_response(qs, &c, &w);
        Gather(c, &as);
        r_side[side] = MomentumResidual<double>(
            boat_.pitch_inertia_kg_m2, in.dt_s, options_.gravity_m_s2, a0, a1, as, in.q_old, in.q,
            qn1, Eigen::Vector3d(w_fixed + Eigen::Vector3d(w.force_N.x(), w.force_N.y(), w.moment_Nm)));
      }
      const Eigen::Vector3d d = (r_side[0] - r_side[1]) / (2 * h);
      if (!chain) {
        j.col(col) += d;
        continue;
      }
      for (int c = 0; c < 3; ++c)
        if (free_[c]) j.col(c) += d * (g_response[c] / g_response[0]);
    }
  }
  for (int d = 0; d < 3; ++d)
    if (!free_[d]) {
      (*r)[d] = qn1[d] - in.q_fixed[d];
      j.row(d).setZero();
      j(d, d) = 1.0;
    }
  if (jac) *jac = j;
}

BodyStepSummary PlanarBody::Solve(const BodyStepInput& in, Eigen::Vector3d* q_new) const {
  BodyStepSummary sum;
  Eigen::Vector3d q = 2 * in.q - in.q_old;  // constant-velocity predictor
  for (int d = 0; d < 3; ++d)
    if (!free_[d]) q[d] = in.q_fixed[d];
  Eigen::Vector3d r;
  Eigen::Matrix3d j;
  for (int it = 0; it < options_.max_newton_iterations; ++it) {
    Residual(in, q, &r, &j);
    const Eigen::Vector3d dq = j.fullPivLu().solve(-r);
    q += dq;
    ++sum.newton_iterations;
    if (!dq.allFinite()) break;
    if (dq.cwiseAbs().maxCoeff() <= options_.newton_tolerance) {
      sum.converged = true;
      break;
    }
  }
  Residual(in, q, &r, nullptr);
  sum.residual = r.cwiseAbs().maxCoeff();
  *q_new = q;
  if (!sum.converged)
    sum.message = q.allFinite()
                      ? fmt::format("body Newton did not converge in {} iterations",
                                    options_.max_newton_iterations)
                      : "body state is not finite";
  return sum;
}

}  // namespace rowflow
