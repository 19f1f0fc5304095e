#include "solver/body/planar_body.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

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
  const double c = std::cos(q[2]), s = std::sin(q[2]);
  return {q[0] + c * p.x() - s * p.y(), q[1] + s * p.x() + c * p.y()};
}

namespace {
// d/dphi of R(phi) p.
Eigen::Vector2d RotatedDerivative(double phi, const Eigen::Vector2d& p) {
  const double c = std::cos(phi), s = std::sin(phi);
  return {-s * p.x() - c * p.y(), c * p.x() - s * p.y()};
}
}  // namespace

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
  Gather(*in.crew_new, &a2);
  const Eigen::Vector2d o(in.q[0], in.q[1]);
  const double g = options_.gravity_m_s2, dt2 = in.dt_s * in.dt_s;
  Eigen::Vector2d lin = Eigen::Vector2d::Zero();
  double ang = boat_.pitch_inertia_kg_m2 * (qn1[2] - 2 * in.q[2] + in.q_old[2]);
  Eigen::Vector2d dlin_dphi = Eigen::Vector2d::Zero();
  Eigen::Vector3d dang = Eigen::Vector3d(0, 0, boat_.pitch_inertia_kg_m2);
  double mass = 0, gravity_moment = 0;
  for (size_t k = 0; k < a1.size(); ++k) {
    const double m = a1[k].mass_kg;
    const Eigen::Vector2d p0 = BodyToWorld(in.q_old, a0[k].position_m) - o;
    const Eigen::Vector2d p1 = BodyToWorld(in.q, a1[k].position_m) - o;
    const Eigen::Vector2d p2 = BodyToWorld(qn1, a2[k].position_m) - o;
    lin += m * (p2 - 2 * p1 + p0);
    ang += m * (Cross2(p1, p2) - Cross2(p0, p1));
    const Eigen::Vector2d dp2 = RotatedDerivative(qn1[2], a2[k].position_m);
    dlin_dphi += m * dp2;
    dang[0] += m * Cross2(p1, Eigen::Vector2d(1, 0));
    dang[1] += m * Cross2(p1, Eigen::Vector2d(0, 1));
    dang[2] += m * Cross2(p1, dp2);
    mass += m;
    gravity_moment -= g * m * p1.x();
  }
  Wrench w = in.explicit_wrench;
  w.force_N.y() -= mass * g;
  w.moment_Nm += gravity_moment;
  lin -= dt2 * w.force_N;
  ang -= dt2 * w.moment_Nm;
  Eigen::Matrix3d j;
  j << mass, 0, dlin_dphi.x(), 0, mass, dlin_dphi.y(), dang[0], dang[1], dang[2];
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
  if (in.position_wrench || in.velocity_wrench) {
    const Eigen::Vector3d f = implicit(qn1);
    lin -= dt2 * f.head<2>();
    ang -= dt2 * f[2];
    if (jac) {
      for (int c = 0; c < 3; ++c) {
        const double h = 1e-7;
        Eigen::Vector3d qp = qn1, qm = qn1;
        qp[c] += h;
        qm[c] -= h;
        j.col(c) -= dt2 * (implicit(qp) - implicit(qm)) / (2 * h);
      }
    }
  }
  *r << lin, ang;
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
