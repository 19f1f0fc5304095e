#include "adjoint/scull_step_linearization.h"

#include <fmt/format.h>

#include <ceres/jet.h>

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

#include "adjoint/body_step_linearization.h"
#include "adjoint/crew_drive_linearization.h"
#include "adjoint/crew_linearization.h"
#include "adjoint/hull_coupling_linearization.h"
#include "solver/body/friction_drag_law.h"
#include "solver/body/momentum_residual.h"
#include "solver/linalg/smooth_step.h"

namespace rowflow::adjoint {

double ScullStateVector::Dot(const ScullStateVector& o) const {
  double s = q_old.dot(o.q_old) + q.dot(o.q) + flow_wrench.dot(o.flow_wrench) +
             flow_wrench_old.dot(o.flow_wrench_old) + wetted_area_m2 * o.wetted_area_m2 +
             frame_velocity_m_s * o.frame_velocity_m_s;
  if (u_m_s.size()) s += (u_m_s.array() * o.u_m_s.array()).sum();
  if (head_m.size()) s += head_m.dot(o.head_m) + eta_m.dot(o.eta_m);
  if (w_m_s.size()) s += (w_m_s.array() * o.w_m_s.array()).sum();
  if (crew_drive.size() && o.crew_drive.size()) s += crew_drive.dot(o.crew_drive);
  return s;
}

void ScullStateVector::Axpy(double a, const ScullStateVector& x) {
  q_old += a * x.q_old;
  q += a * x.q;
  flow_wrench += a * x.flow_wrench;
  flow_wrench_old += a * x.flow_wrench_old;
  wetted_area_m2 += a * x.wetted_area_m2;
  frame_velocity_m_s += a * x.frame_velocity_m_s;
  if (x.u_m_s.size()) u_m_s += a * x.u_m_s;
  if (x.head_m.size()) head_m += a * x.head_m;
  if (x.eta_m.size()) eta_m += a * x.eta_m;
  if (x.w_m_s.size()) w_m_s += a * x.w_m_s;
  if (x.crew_drive.size()) crew_drive += a * x.crew_drive;
}

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Partial Jacobians of the body's momentum residual (body/momentum_residual.h)
// with friction drag on the central velocity, at (q^{n+1}; q^n, q^{n-1},
// W, S): W the rest of the applied wrench (about O), S the wetted area.
struct BodyResidualPartials {
  Mat3 q_new, q, q_old, wrench;
  Vec3 area;
  Mat3 friction;  // columns: d/d(ittc_a, ittc_b, form_factor_k)
};

// surge_only adds that mode's linear hydrostatic restoring, weighted
// theta_b, 1 - 2 theta_b, theta_b over q^{n+1}, q^n, q^{n-1} (moments moved
// to O), and its heave and pitch damping on the central velocity
// (ScullModel::Step). a0, a1, a2: all masses at the three levels (the
// body's order); k: the model's equilibrium constants.
template <typename T>
Eigen::Matrix<T, 3, 1> BodyResidual(const ScullModel& model, const EquilibriumConstantsT<T>& k,
                                    const std::vector<PointMassT<T>>& a0,
                                    const std::vector<PointMassT<T>>& a1,
                                    const std::vector<PointMassT<T>>& a2,
                                    const Eigen::Matrix<T, 3, 1>& q_old,
                                    const Eigen::Matrix<T, 3, 1>& q,
                                    const Eigen::Matrix<T, 3, 1>& q_new,
                                    const Eigen::Matrix<T, 3, 1>& wrench, const T& area,
                                    const Eigen::Matrix<T, 3, 1>& friction, bool surge_only) {
  using std::cos;
  using std::sin;
  const ScullConfig& s = model.scull();
  const double dt = model.dt_s();
  Eigen::Matrix<T, 3, 1> w = wrench;
  if (surge_only) {
    const double tb = model.body().options().implicit_weight;
    // Restoring at q_x (force z, moment about its own reference), moved to
    // O: Cross2(X_x - O, (0, f_z)) = (x_x - x_O) f_z.
    auto restoring = [&](const Eigen::Matrix<T, 3, 1>& qx) {
      const T dz = qx[1] - k.deck_height_m, dphi = qx[2] - k.pitch_rad;
      const T fz = k.heave_force_N - (k.stiffness(0, 0) * dz + k.stiffness(0, 1) * dphi);
      const T m = k.pitch_moment_Nm - (k.stiffness(1, 0) * dz + k.stiffness(1, 1) * dphi);
      return Eigen::Matrix<T, 3, 1>(T(0.0), fz, m + (qx[0] - q[0]) * fz);
    };
    w += (1 - 2 * tb) * restoring(q) + tb * restoring(q_old) + tb * restoring(q_new);
    const Eigen::Matrix<T, 3, 1> v = (q_new - q_old) / (2 * dt);
    w[1] -= k.heave_damping_N_s_m * v[1];
    w[2] -= k.pitch_damping_N_m_s * v[2];
  }
  if (s.friction_drag) {
    const T v = (q_new[0] - q_old[0]) / (2 * dt);
    const T drag = FrictionDragLaw<T>(s.drag, friction[0], friction[1], friction[2],
                                      model.config().flow.density_kg_m3, k.friction_length_m,
                                      area, v);
    const Eigen::Vector2d p = model.friction_point_m();
    const T arm_z = sin(q[2]) * p.x() + cos(q[2]) * p.y();
    w[0] -= drag;
    w[2] += arm_z * drag;  // Cross2(R(phi) p, (-D, 0))
  }
  Eigen::Matrix<T, 3, 1> r =
      MomentumResidual<T, T>(model.body().boat().pitch_inertia_kg_m2, dt,
                             model.body().options().gravity_m_s2, a0, a1, a2, q_old, q, q_new, w);
  // Held DOFs: q_j^{n+1} - q_j^0.
  for (int d = 0; d < 3; ++d)
    if (!model.body().dof_free(d)) r[d] = q_new[d] - k.q_initial[d];
  return r;
}

template <typename T>
std::vector<PointMassT<T>> AsScalar(const std::vector<PointMass>& masses) {
  std::vector<PointMassT<T>> out;
  out.reserve(masses.size());
  for (const PointMass& p : masses)
    out.push_back({T(p.mass_kg), {T(p.position_m.x()), T(p.position_m.y())}});
  return out;
}

// a0, a1, a2: all masses at the three levels (PlanarBody::Gather).
BodyResidualPartials DifferentiateBodyResidual(const ScullModel& model,
                                               const std::vector<PointMass>& a0,
                                               const std::vector<PointMass>& a1,
                                               const std::vector<PointMass>& a2,
                                               const Vec3& q_old, const Vec3& q, const Vec3& q_new,
                                               const Vec3& wrench, double area, bool surge_only) {
  using Jet = ceres::Jet<double, 16>;
  const FrictionDragOptions& drag = model.scull().drag;
  Eigen::Matrix<Jet, 3, 1> jn, jq, jo, jw,
      jf(Jet(drag.ittc_a, 13), Jet(drag.ittc_b, 14), Jet(drag.form_factor_k, 15));
  for (int c = 0; c < 3; ++c) {
    jn[c] = Jet(q_new[c], c);
    jq[c] = Jet(q[c], 3 + c);
    jo[c] = Jet(q_old[c], 6 + c);
    jw[c] = Jet(wrench[c], 9 + c);
  }
  const Jet ja(area, 12);
  const Eigen::Matrix<Jet, 3, 1> r =
      BodyResidual<Jet>(model, ModelConstants<Jet>(model), AsScalar<Jet>(a0), AsScalar<Jet>(a1),
                        AsScalar<Jet>(a2), jo, jq, jn, jw, ja, jf, surge_only);
  BodyResidualPartials p;
  for (int row = 0; row < 3; ++row) {
    p.q_new.row(row) = r[row].v.segment<3>(0).transpose();
    p.q.row(row) = r[row].v.segment<3>(3).transpose();
    p.q_old.row(row) = r[row].v.segment<3>(6).transpose();
    p.wrench.row(row) = r[row].v.segment<3>(9).transpose();
    p.area[row] = r[row].v[12];
    p.friction.row(row) = r[row].v.segment<3>(13).transpose();
  }
  return p;
}

BodyResidualPartials DifferentiateBodyResidual(const ScullModel& model, const ScullStepTrace& tr,
                                               const Vec3& q_old, const Vec3& q, const Vec3& q_new,
                                               const Vec3& wrench, double area,
                                               bool surge_only = false) {
  std::vector<PointMass> a0, a1, a2;
  model.body().Gather(tr.crew_old, &a0);
  model.body().Gather(tr.crew.masses, &a1);
  model.body().Gather(tr.crew_new, &a2);
  return DifferentiateBodyResidual(model, a0, a1, a2, q_old, q, q_new, wrench, area, surge_only);
}

// d(residual)/d(positions) of the crew's segments at the three levels
// (3 x 2 n each, columns (x, y) per segment), at the same point.
void DifferentiateSegmentPositions(const ScullModel& model, const std::vector<PointMass>& a0,
                                   const std::vector<PointMass>& a1,
                                   const std::vector<PointMass>& a2, int crew_offset,
                                   const Vec3& q_old, const Vec3& q, const Vec3& q_new,
                                   const Vec3& wrench, double area, bool surge_only,
                                   Eigen::MatrixXd* level0, Eigen::MatrixXd* level1,
                                   Eigen::MatrixXd* level2) {
  using J = ceres::Jet<double, 6>;
  const int n = static_cast<int>(a1.size()) - crew_offset;
  level0->setZero(3, 2 * n);
  level1->setZero(3, 2 * n);
  level2->setZero(3, 2 * n);
  std::vector<PointMassT<J>> j0 = AsScalar<J>(a0), j1 = AsScalar<J>(a1), j2 = AsScalar<J>(a2);
  auto constant = [](const Vec3& v) { return Eigen::Matrix<J, 3, 1>(J(v[0]), J(v[1]), J(v[2])); };
  const FrictionDragOptions& drag = model.scull().drag;
  const Eigen::Matrix<J, 3, 1> jf(J(drag.ittc_a), J(drag.ittc_b), J(drag.form_factor_k));
  const EquilibriumConstantsT<J> k = ModelConstants<J>(model);
  for (int s = 0; s < n; ++s) {
    const int g = crew_offset + s;
    std::vector<PointMassT<J>>* levels[3] = {&j0, &j1, &j2};
    for (int l = 0; l < 3; ++l)
      for (int c = 0; c < 2; ++c) (*levels[l])[g].position_m[c].v[2 * l + c] = 1.0;
    const Eigen::Matrix<J, 3, 1> r =
        BodyResidual<J>(model, k, j0, j1, j2, constant(q_old), constant(q), constant(q_new),
                        constant(wrench), J(area), jf, surge_only);
    for (int row = 0; row < 3; ++row)
      for (int c = 0; c < 2; ++c) {
        (*level0)(row, 2 * s + c) = r[row].v[c];
        (*level1)(row, 2 * s + c) = r[row].v[2 + c];
        (*level2)(row, 2 * s + c) = r[row].v[4 + c];
      }
    for (int l = 0; l < 3; ++l)
      for (int c = 0; c < 2; ++c) (*levels[l])[g].position_m[c].v[2 * l + c] = 0.0;
  }
}

// Dynamic oars: d(residual)/d(crew parameters) (3 x CrewParameterNames) at
// fixed segment positions (the three levels' segments, rower by rower):
// the masses' kg and the equilibrium's constants, each chunk in turn.
// `wrench`: the whole applied wrench, oars included (their loads are the
// drive's state, not the parameters').
Eigen::MatrixXd DifferentiateCrewAtPositions(const ScullModel& model, const CrewLinearization& crew,
                                             const std::vector<PointMass>& s0,
                                             const std::vector<PointMass>& s1,
                                             const std::vector<PointMass>& s2, const Vec3& q_old,
                                             const Vec3& q, const Vec3& q_new, const Vec3& wrench,
                                             double area, bool surge_only) {
  using J = CrewJet;
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(3, crew.num_parameters());
  const FrictionDragOptions& drag = model.scull().drag;
  auto constant = [](const Vec3& v) { return Eigen::Matrix<J, 3, 1>(J(v[0]), J(v[1]), J(v[2])); };
  const Eigen::Matrix<J, 3, 1> jf(J(drag.ittc_a), J(drag.ittc_b), J(drag.form_factor_k));
  for (int c = 0; c < crew.num_chunks(); ++c) {
    const Eigen::Matrix<J, 3, 1> r = BodyResidual<J>(
        model, crew.constants(c), crew.GatheredWithPositions(c, s0),
        crew.GatheredWithPositions(c, s1), crew.GatheredWithPositions(c, s2), constant(q_old),
        constant(q), constant(q_new), constant(wrench), J(area), jf, surge_only);
    for (int row = 0; row < 3; ++row) {
      Eigen::VectorXd d = Eigen::VectorXd::Zero(crew.num_parameters());
      crew.AddDerivatives(c, r[row], 1.0, &d);
      out.row(row) += d.transpose();
    }
  }
  return out;
}

// Dynamic oars: the body's residual R at one candidate q^{n+1} (the
// predictor's or the converged one) with the drive's response there. The
// segments at t^{n+1} and this step's oar force follow the pins' speed
// U(q^n, q^{n+1}); z the drive's state (adjoint/crew_drive_linearization.h).
struct DriveResponse {
  BodyResidualPartials body;  // at fixed segments and oar force
  // dR/dz^n (the segments at t^{n-1}, t^n, the step before's oar force)
  // and dR/dz^{n+1} (the segments at t^{n+1}, this step's oar force).
  Eigen::MatrixXd rz, rzn;
  // The drive's step: dz^{n+1} = a dz^n + b dU + c d(ln P).
  Eigen::MatrixXd a;
  Eigen::VectorXd b, c;
  Vec3 g_new = Vec3::Zero(), g_q = Vec3::Zero();  // dU/dq^{n+1}, dU/dq^n
  Vec3 phi = Vec3::Zero();       // dR/dphi^n through this step's oar force's turn
  Vec3 response = Vec3::Zero();  // rzn b = dR/dU
  Mat3 jacobian = Mat3::Zero();  // dR/dq^{n+1} with the response
  Eigen::PartialPivLU<Mat3> lu;  // of jacobian
  // With crew parameters p: dz^{n+1}/dp at fixed z^n and U, and dR/dp at
  // fixed segment positions (the masses' kg and the equilibrium's
  // constants), empty without.
  Eigen::MatrixXd p, rp;
  // dR/dp at fixed q^{n+1} and drive state, through both.
  Eigen::MatrixXd CrewColumns() const { return rp + rzn * p; }
  // R's change at fixed q^{n+1} from the drive's state, q^n through U and
  // the turn, and the target power.
  Vec3 Rhs(const Vec3& dq, const Eigen::VectorXd& dz, double dlnp) const {
    return rz * dz + rzn * (a * dz + c * dlnp) + response * g_q.dot(dq) + phi * dq[2];
  }
  // Rhs transposed: adds to *dq_bar and *dz_bar, returns d(ln P)'s part.
  double AddRhsAdjoint(const Vec3& r_bar, Vec3* dq_bar, Eigen::VectorXd* dz_bar) const {
    const Eigen::VectorXd zr = rzn.transpose() * r_bar;
    *dz_bar += rz.transpose() * r_bar + a.transpose() * zr;
    *dq_bar += g_q * response.dot(r_bar);
    (*dq_bar)[2] += phi.dot(r_bar);
    return c.dot(zr);
  }
  // The drive's state at t^{n+1} given dq^{n+1}.
  Eigen::VectorXd Next(const Vec3& dq, const Vec3& dq_new, const Eigen::VectorXd& dz,
                       double dlnp) const {
    return a * dz + c * dlnp + b * (g_new.dot(dq_new) + g_q.dot(dq));
  }
};

// wrench_base: the applied wrench without this step's oar force (the
// explicit part, and for the predictor the guessed flow part).
DriveResponse DifferentiateDriveResponse(const ScullModel& model, CrewDriveLinearization* drive,
                                         const CrewLinearization* crew, const ScullState& before,
                                         const Vec3& q_at, const Vec3& wrench_base, double dt,
                                         bool surge_only) {
  DriveResponse r;
  const CrewDriveState& zn = before.crew_drive;
  const double u = model.PinSpeed(before.q, q_at);
  CrewDriveStep step;
  model.crew_drive()->Advance(zn, before.time_s, dt, u, &step);
  double now = 0;
  for (const OarLoads& l : step.loads) now += l.propulsive_force_N;
  const double phi = before.q[2], h = model.scull().crew.mounting.handle_height_m;
  const Vec3 along(std::cos(phi), std::sin(phi), -h);  // dW / d(oar force along x_b)
  const Vec3 wrench = wrench_base + 0.5 * now * along;
  std::vector<PointMass> crew_old, crew_now, a0, a1, a2;
  model.CrewMassesOf(before, &crew_old, &crew_now);  // the crew's kg (ScullModel::Step)
  model.body().Gather(crew_old, &a0);
  model.body().Gather(crew_now, &a1);
  model.body().Gather(step.masses, &a2);
  r.body = DifferentiateBodyResidual(model, a0, a1, a2, before.q_old, before.q, q_at, wrench,
                                     before.wetted_area_m2, surge_only);
  Eigen::MatrixXd g0, g1, g2;
  const int offset = static_cast<int>(a1.size() - zn.masses.size());
  DifferentiateSegmentPositions(model, a0, a1, a2, offset, before.q_old, before.q, q_at, wrench,
                                before.wetted_area_m2, surge_only, &g0, &g1, &g2);
  const int nz = drive->size(), ns = drive->num_segments();
  r.rz.setZero(3, nz);
  r.rzn.setZero(3, nz);
  r.rz.middleCols(drive->masses_old_offset(), 2 * ns) = g0;
  r.rz.middleCols(drive->masses_offset(), 2 * ns) = g1;
  r.rzn.middleCols(drive->masses_offset(), 2 * ns) = g2;
  const Vec3 force_column = 0.5 * r.body.wrench * along;
  for (int i = 0; i < drive->num_rowers(); ++i) {
    const int col = i * CrewDriveLinearization::kRowerValues +
                    CrewDriveLinearization::kHalfOldPropulsive;
    r.rz.col(col) += force_column;
    r.rzn.col(col) += force_column;
  }
  r.phi = r.body.wrench * Vec3(-std::sin(phi), std::cos(phi), 0.0) * (0.5 * now);
  // U^{n+1/2} = (cos phi' dx + sin phi' dz - h dphi) / dt, phi' the step's
  // mean pitch (ScullModel::PinSpeed).
  r.g_new = model.PinSpeedGradient(before.q, q_at);
  const double pm = 0.5 * (before.q[2] + q_at[2]);
  const double dx = q_at[0] - before.q[0], dzz = q_at[1] - before.q[1];
  r.g_q = Vec3(-std::cos(pm), -std::sin(pm), 0.5 * (-std::sin(pm) * dx + std::cos(pm) * dzz) + h) / dt;
  drive->Linearize(zn, before.time_s, dt, u);
  r.a = drive->state_jacobian();
  r.b = drive->speed_jacobian();
  r.c = drive->power_jacobian();
  r.response = r.rzn * r.b;
  r.jacobian = r.body.q_new + r.response * r.g_new.transpose();
  r.lu.compute(r.jacobian);
  if (crew) {
    drive->LinearizeParameters(*crew, zn, before.time_s, dt, u);
    r.p = drive->parameter_jacobian();
    r.rp = DifferentiateCrewAtPositions(model, *crew, crew_old, crew_now, step.masses,
                                        before.q_old, before.q, q_at, wrench,
                                        before.wetted_area_m2, surge_only);
  }
  return r;
}

// d(residual)/d(crew parameters) (3 x CrewParameterNames) at the same
// point: the masses at the three levels of the step from before.time_s, the
// oars' wrench at t^n (turned by phi^n) and the equilibrium constants, each
// chunk of `crew` in turn. `wrench` is the rest of the applied wrench (as
// DifferentiateBodyResidual's); the oars' part of it is replaced by its Jet.
// The crew with one chunk's derivatives at the step's three levels.
struct CrewLevels {
  std::vector<PointMassT<CrewJet>> a0, a1, a2;  // all masses, body order
  CrewStateT<CrewJet> now;                      // t^n: segments and oars
};
std::vector<CrewLevels> CrewLevelsOf(const CrewLinearization& crew, double t_s, double dt) {
  std::vector<CrewLevels> levels(crew.num_chunks());
  for (int c = 0; c < crew.num_chunks(); ++c) {
    CrewLevels& l = levels[c];
    l.now = crew.StateAt(c, t_s);
    l.a0 = crew.GatheredMassesAt(c, t_s - dt);
    l.a1 = crew.GatheredMassesAt(c, t_s);
    l.a2 = crew.GatheredMassesAt(c, t_s + dt);
  }
  return levels;
}

Eigen::MatrixXd DifferentiateCrew(const ScullModel& model, const CrewLinearization& crew,
                                  const std::vector<CrewLevels>& levels, const Vec3& q_old,
                                  const Vec3& q, const Vec3& q_new, const Vec3& wrench,
                                  const Vec3& oar_wrench, double area, bool surge_only) {
  using std::cos;
  using std::sin;
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(3, crew.num_parameters());
  const FrictionDragOptions& drag = model.scull().drag;
  using J = CrewJet;
  auto constant = [](const Vec3& v) { return Eigen::Matrix<J, 3, 1>(J(v[0]), J(v[1]), J(v[2])); };
  const Eigen::Matrix<J, 3, 1> jf(J(drag.ittc_a), J(drag.ittc_b), J(drag.form_factor_k));
  for (int c = 0; c < crew.num_chunks(); ++c) {
    const CrewStateT<J>& now = levels[c].now;
    const J fx = now.oar_wrench_body.force_N.x();
    Eigen::Matrix<J, 3, 1> w = constant(wrench - oar_wrench);
    w[0] += cos(q[2]) * fx;
    w[1] += sin(q[2]) * fx;
    w[2] += now.oar_wrench_body.moment_Nm;
    const Eigen::Matrix<J, 3, 1> r =
        BodyResidual<J>(model, crew.constants(c), levels[c].a0, levels[c].a1, levels[c].a2,
                        constant(q_old), constant(q),
                        constant(q_new), w, J(area), jf, surge_only);
    for (int row = 0; row < 3; ++row) {
      Eigen::VectorXd d = Eigen::VectorXd::Zero(crew.num_parameters());
      crew.AddDerivatives(c, r[row], 1.0, &d);
      out.row(row) += d.transpose();
    }
  }
  return out;
}

Vec3 AsVector(const Wrench& w) { return {w.force_N.x(), w.force_N.y(), w.moment_Nm}; }

// The adjoint of the oars' and air drag's wrench at t^n (turned by the pitch
// phi^n, air drag on v^{n-1/2}), added to out->q and out->q_old.
// fx: the oars' force along x_b at t^n (N).
void ExplicitWrenchAdjoint(const ScullState& b, double fx, double air_coefficient, double dt,
                           const Vec3& w_bar, ScullStateVector* out) {
  const double u = (b.q[0] - b.q_old[0]) / dt;
  const double phi = b.q[2];
  out->q[2] += -std::sin(phi) * fx * w_bar[0] + std::cos(phi) * fx * w_bar[1];
  const double du_bar = -2 * air_coefficient * std::abs(u) * w_bar[0];
  out->q[0] += du_bar / dt;
  out->q_old[0] -= du_bar / dt;
}

}  // namespace

struct ScullStepLinearization::Impl {
  Impl(const ScullModel& m, const CrewLinearization* c)
      : model(m),
        crew(c),
        flow(m.has_flow() ? std::make_unique<FlowStepLinearization>(m.flow_case()->step()) : nullptr) {}
  const ScullModel& model;
  const CrewLinearization* crew;                 // null: no crew derivatives
  std::unique_ptr<FlowStepLinearization> flow;  // null in the surge-only mode
  // d(predictor's, coupled solve's residual)/d(crew parameters), 3 x n
  // (surge-only: the predictor's is the step's).
  Eigen::MatrixXd predictor_crew, coupled_crew;
  const ScullState* before = nullptr;
  const ScullState* after = nullptr;
  const ScullStepTrace* trace = nullptr;
  bool boat_fixed = false;
  std::vector<int> dofs;
  double theta_b = 0.25, dt = 0.0;
  BodyResidualPartials predictor, coupled;
  Eigen::PartialPivLU<Mat3> predictor_lu;
  HullSamples coupled_hull;  // the coupled solve's samples at q^{n+1}
  CoupledBodyBlock block;
  Eigen::MatrixXd origin_rows;  // m x 2: ps sum (A/Q) depth d arm / dO over pressed samples
  // The samples at q^{n+1} under water, for the flow wrench and wetted area
  // at t^{n+1}.
  struct Wet {
    int cell;
    double w, depth, psi, psi_x, psi_y, x;
    Eigen::Vector3d dpsi;
    Eigen::Matrix<double, 2, 3> dgrad;
  };
  std::vector<Wet> wet;
  double air_coefficient = 0.0;  // air drag -c u |u|, kg/m
  Vec3 oar_wrench = Vec3::Zero();  // the oars' world wrench at t^n (about O)
  double oar_fx = 0.0;             // its force along x_b (N)
  // Dynamic oars (null otherwise): the drive's step and the residuals'
  // response to it.
  std::unique_ptr<CrewDriveLinearization> drive;
  DriveResponse dyn, dyn_pred;  // at q^{n+1} and (flow mode) at the predictor's q0
  // z's tangent, or zero when the vector carries none.
  Eigen::VectorXd DriveOf(const ScullStateVector& v) const {
    return v.crew_drive.size() ? v.crew_drive : Eigen::VectorXd::Zero(drive->size());
  }

  int m() const { return static_cast<int>(dofs.size()); }
  // The flow wrench and wetted area at t^{n+1} (the samples `wet`): their
  // tangent from the head's (fo.head_m) and the pose's (dq_new), and its
  // transpose, which adds to fo_bar->head_m and *dq_new_bar.
  void WetTangent(const FlowStepOutputs& fo, const Vec3& dq_new, Vec3* dw_new,
                  double* darea) const;
  void WetAdjoint(const Vec3& wrench_bar, double area_bar, FlowStepOutputs* fo_bar,
                  Vec3* dq_new_bar) const;
  // d(pose)/d(q) applied to dq: S_x moves the hull only in the inertial frame.
  Vec3 PoseOf(const Vec3& dq) const { return {boat_fixed ? 0.0 : dq[0], dq[1], dq[2]}; }
};

void ScullStepLinearization::Impl::WetTangent(const FlowStepOutputs& fo, const Vec3& dq_new,
                                              Vec3* dw_new, double* darea) const {
  const Vec3 dpose = PoseOf(dq_new);
  const ScullState& af = *after;
  const Eigen::Vector2d ref(model.PoseOf(af.q).x_m, af.q[1]);
  const Eigen::Vector2d dref(boat_fixed ? 0.0 : dq_new[0], dq_new[1]);
  const double rg = model.config().flow.density_kg_m3 * model.config().flow.gravity_m_s2;
  const double dw_scale = model.config().hull.waterline_depth_scale_m;
  *dw_new = Vec3::Zero();
  *darea = 0.0;
  for (const Wet& s : wet) {
    const double dpsi = s.dpsi.dot(dpose), dpx = s.dgrad.row(0).dot(dpose),
                 dpy = s.dgrad.row(1).dot(dpose);
    const double ddepth = fo.head_m[s.cell] - dpsi;
    const double lever = (s.x - ref.x()) + (s.psi - ref.y()) * s.psi_x;
    (*dw_new)[0] += -s.w * rg * (ddepth * s.psi_x + s.depth * dpx);
    (*dw_new)[1] += s.w * rg * ddepth;
    (*dw_new)[2] += s.w * rg *
                    (ddepth * lever + s.depth * (-dref.x() + (dpsi - dref.y()) * s.psi_x +
                                                 (s.psi - ref.y()) * dpx));
    const double slope = std::sqrt(1 + s.psi_x * s.psi_x + s.psi_y * s.psi_y);
    const double x = dw_scale > 0 ? s.depth / dw_scale : 1.0;
    const double wetted = dw_scale > 0 ? SmoothStep5(x) : 1.0;
    const double dwet = dw_scale > 0 && x < 1 ? 30 * x * x * (1 - x) * (1 - x) / dw_scale : 0.0;
    *darea += s.w * ((s.psi_x * dpx + s.psi_y * dpy) / slope * wetted + slope * dwet * ddepth);
  }
}

void ScullStepLinearization::Impl::WetAdjoint(const Vec3& wrench_bar, double area_bar,
                                              FlowStepOutputs* fo_bar, Vec3* dq_new_bar) const {
  Vec3 dpose_bar = Vec3::Zero();
  Eigen::Vector2d dref_bar = Eigen::Vector2d::Zero();
  const ScullState& af = *after;
  const Eigen::Vector2d ref(model.PoseOf(af.q).x_m, af.q[1]);
  const double rg = model.config().flow.density_kg_m3 * model.config().flow.gravity_m_s2;
  const double dw_scale = model.config().hull.waterline_depth_scale_m;
  const Vec3& wb = wrench_bar;
  for (const Wet& s : wet) {
    const double lever = (s.x - ref.x()) + (s.psi - ref.y()) * s.psi_x;
    const double slope = std::sqrt(1 + s.psi_x * s.psi_x + s.psi_y * s.psi_y);
    const double x = dw_scale > 0 ? s.depth / dw_scale : 1.0;
    const double wetted = dw_scale > 0 ? SmoothStep5(x) : 1.0;
    const double dwet = dw_scale > 0 && x < 1 ? 30 * x * x * (1 - x) * (1 - x) / dw_scale : 0.0;
    const double a_bar = area_bar;
    double ddepth_bar = -s.w * rg * s.psi_x * wb[0] + s.w * rg * wb[1] + s.w * rg * lever * wb[2] +
                        a_bar * s.w * slope * dwet;
    double dpx_bar = -s.w * rg * s.depth * wb[0] + s.w * rg * s.depth * (s.psi - ref.y()) * wb[2] +
                     a_bar * s.w * s.psi_x / slope * wetted;
    const double dpy_bar = a_bar * s.w * s.psi_y / slope * wetted;
    double dpsi_bar = s.w * rg * s.depth * s.psi_x * wb[2];
    dref_bar.x() -= s.w * rg * s.depth * wb[2];
    dref_bar.y() -= s.w * rg * s.depth * s.psi_x * wb[2];
    fo_bar->head_m[s.cell] += ddepth_bar;
    dpsi_bar -= ddepth_bar;
    dpose_bar += dpsi_bar * s.dpsi + dpx_bar * s.dgrad.row(0).transpose() +
                 dpy_bar * s.dgrad.row(1).transpose();
  }
  if (!boat_fixed) (*dq_new_bar)[0] += dpose_bar[0] + dref_bar.x();
  (*dq_new_bar)[1] += dpose_bar[1] + dref_bar.y();
  (*dq_new_bar)[2] += dpose_bar[2];
}

ScullStepLinearization::ScullStepLinearization(const ScullModel& model,
                                               const CrewLinearization* crew) {
  if (model.has_flow() && model.scull().coupling != "implicit")
    throw std::invalid_argument(
        "the scull step's linearization needs dynamics.coupling = \"implicit\" in the flow mode");
  const std::string& oars = model.scull().crew.oars.model;
  const bool dynamic = oars == "dynamic" && model.crew_drive();
  if (oars != "prescribed" && !dynamic)
    throw std::invalid_argument(fmt::format(
        "{} oars.model = \"{}\" yet: gradients need \"prescribed\" or \"dynamic\"",
        "the scull step's linearization does not differentiate", oars));
  impl_ = std::make_unique<Impl>(model, crew);
  if (dynamic) impl_->drive = std::make_unique<CrewDriveLinearization>(model);
}

ScullStepLinearization::~ScullStepLinearization() = default;

FlowLinearizationSummary ScullStepLinearization::Linearize(const ScullState& before,
                                                           const ScullState& after,
                                                           const ScullStepTrace& tr) {
  Impl& m = *impl_;
  const ScullModel& model = m.model;
  const ScullConfig& sc = model.scull();
  m.before = &before;
  m.after = &after;
  m.trace = &tr;
  m.boat_fixed = model.config().frame == "boat_fixed";
  m.theta_b = sc.dynamics.implicit_weight;
  m.dt = model.dt_s();
  m.dofs.clear();
  for (int d = 0; d < 3; ++d)
    if (model.body().dof_free(d)) m.dofs.push_back(d);
  m.air_coefficient = model.air_drag_coefficient_kg_m();
  {
    const double fx = tr.crew.oar_wrench_body.force_N.x(), phi = before.q[2];
    m.oar_wrench = {std::cos(phi) * fx, std::sin(phi) * fx, tr.crew.oar_wrench_body.moment_Nm};
    m.oar_fx = fx;
  }
  if (m.drive) {
    // The oars' force along x_b at t^n in the explicit wrench: half the
    // step before's (the other half, this step's, is the response).
    double old_sum = 0;
    for (const RowerDriveState& r : before.crew_drive.rowers) old_sum += r.half_old.propulsive_force_N;
    m.oar_fx = 0.5 * old_sum;
    m.oar_wrench.setZero();  // the target power acts through the drive's c instead
  }
  if (!m.flow && m.drive) {
    m.dyn = DifferentiateDriveResponse(model, m.drive.get(), m.crew, before, after.q,
                                       tr.explicit_wrench, m.dt, true);
    m.predictor = m.dyn.body;
    m.predictor_lu = m.dyn.lu;
    if (m.crew) m.predictor_crew = m.dyn.CrewColumns();
    FlowLinearizationSummary fs;
    fs.ok = true;
    return fs;
  }
  if (!m.flow) {
    // Surge-only: the body's solve is the step (restoring and damping in
    // its residual).
    m.predictor = DifferentiateBodyResidual(model, tr, before.q_old, before.q, after.q,
                                            tr.explicit_wrench, before.wetted_area_m2, true);
    m.predictor_lu.compute(m.predictor.q_new);
    if (m.crew)
      m.predictor_crew = DifferentiateCrew(model, *m.crew, CrewLevelsOf(*m.crew, before.time_s, m.dt),
                                           before.q_old, before.q, after.q, tr.explicit_wrench,
                                           m.oar_wrench, before.wetted_area_m2, true);
    FlowLinearizationSummary fs;
    fs.ok = true;
    return fs;
  }
  const Vec3 w_n = AsVector(before.flow_wrench);
  // The predictor's wrench adds theta_b W^n to the explicit one.
  if (m.drive) {
    m.dyn_pred = DifferentiateDriveResponse(model, m.drive.get(), m.crew, before, tr.q_predicted,
                                            tr.explicit_wrench + m.theta_b * w_n, m.dt, false);
    m.dyn = DifferentiateDriveResponse(model, m.drive.get(), m.crew, before, after.q,
                                       tr.explicit_wrench, m.dt, false);
    m.predictor = m.dyn_pred.body;
    m.predictor_lu = m.dyn_pred.lu;
    m.coupled = m.dyn.body;
    if (m.crew) {
      m.predictor_crew = m.dyn_pred.CrewColumns();
      m.coupled_crew = m.dyn.CrewColumns();
    }
  } else {
    m.predictor = DifferentiateBodyResidual(model, tr, before.q_old, before.q, tr.q_predicted,
                                            tr.explicit_wrench + m.theta_b * w_n,
                                            before.wetted_area_m2);
    m.predictor_lu.compute(m.predictor.q_new);
    m.coupled = DifferentiateBodyResidual(model, tr, before.q_old, before.q, after.q,
                                          tr.explicit_wrench, before.wetted_area_m2);
  }
  if (m.crew && !m.drive) {
    // The crew evaluated once for both residuals.
    const std::vector<CrewLevels> levels = CrewLevelsOf(*m.crew, before.time_s, m.dt);
    m.predictor_crew = DifferentiateCrew(model, *m.crew, levels, before.q_old, before.q,
                                         tr.q_predicted, tr.explicit_wrench + m.theta_b * w_n,
                                         m.oar_wrench, before.wetted_area_m2, false);
    m.coupled_crew = DifferentiateCrew(model, *m.crew, levels, before.q_old, before.q, after.q,
                                       tr.explicit_wrench, m.oar_wrench, before.wetted_area_m2,
                                       false);
  }
  // The coupled solve's samples at q^{n+1}, its body block and the arms'
  // dependence on O.
  // (The state's own samples at q^{n+1} when they cover the same cells, as
  // in the boat-fixed frame they nearly always do: the same points.)
  if (after.hull.cells == tr.coupled_hull.cells &&
      after.hull.samples_per_cell == tr.coupled_hull.samples_per_cell) {
    m.coupled_hull = after.hull;
  } else {
    m.coupled_hull = tr.coupled_hull;
    ResampleHull(model.hull_shape(), model.PoseOf(after.q), &m.coupled_hull);
  }
  const Eigen::Vector2d o(m.boat_fixed ? model.config().motion.x0_m : before.q[0], before.q[1]);
  // Only the pressed samples (Psi_q <= H_i, the flow linearization's
  // convention, H the elevation solve's: the correction step, when there
  // is one, moves the state's head after the body's solve) enter the block.
  if (tr.flow.passes.empty()) {
    FlowLinearizationSummary fs;
    fs.message = "the step's flow trace is empty (ScullModel::Step fills it)";
    return fs;
  }
  std::vector<char> pressed(m.coupled_hull.psi_m.size(), 0);
  for (size_t slot = 0; slot < m.coupled_hull.cells.size(); ++slot) {
    const int qn = m.coupled_hull.samples_per_cell, i = m.coupled_hull.cells[slot];
    for (int a = 0; a < qn; ++a)
      pressed[slot * qn + a] = m.coupled_hull.psi_m[slot * qn + a] <= tr.flow.passes.back().head_m[i];
  }
  const HullCouplingGeometry g = LinearizeHullCoupling(
      model.hull_shape(), model.PoseOf(after.q), m.coupled_hull, m.dofs, m.boat_fixed, o, &pressed);
  const int nm = m.m();
  m.block.num_dofs = nm;
  m.block.psi_sensitivity = g.psi_sensitivity;
  m.block.force_arm = g.force_arm;
  m.block.force_arm_derivative = g.force_arm_derivative;
  m.block.residual_jacobian.resize(nm, nm);
  for (int a = 0; a < nm; ++a)
    for (int b = 0; b < nm; ++b)
      m.block.residual_jacobian(a, b) =
          (m.drive ? m.dyn.jacobian : m.coupled.q_new)(m.dofs[a], m.dofs[b]);
  const double rho = model.config().flow.density_kg_m3, grav = model.config().flow.gravity_m_s2;
  m.block.pressure_scale = rho * grav * m.theta_b * m.dt * m.dt;
  const Eigen::VectorXd& area = model.flow_case()->step().cell_area_m2();
  const HullSamples& ch = m.coupled_hull;
  const int qn = ch.samples_per_cell;
  m.origin_rows.setZero(nm, 2);
  for (size_t slot = 0; slot < ch.cells.size(); ++slot) {
    const int i = ch.cells[slot];
    for (int a = 0; a < qn; ++a) {
      const size_t k = slot * qn + a;
      const double depth = tr.flow.passes.back().head_m[i] - ch.psi_m[k];
      if (depth <= 0) continue;
      for (int r = 0; r < nm; ++r)
        for (int c = 0; c < 2; ++c)
          m.origin_rows(r, c) +=
              m.block.pressure_scale * area[i] / qn * depth * g.force_arm_origin(k, 2 * r + c);
    }
  }
  FlowLinearizationSummary fs =
      m.flow->Linearize(m.dt, before.flow, &m.coupled_hull, tr.frame, tr.flow, &m.block);
  if (!fs.ok) return fs;
  // The wetted samples at q^{n+1} (the state's own samples there).
  m.wet.clear();
  const HullSamples& h = after.hull;
  for (size_t slot = 0; slot < h.cells.size(); ++slot) {
    const int i = h.cells[slot];
    for (int a = 0; a < h.samples_per_cell; ++a) {
      const size_t k = slot * h.samples_per_cell + a;
      const double depth = after.flow.head_m[i] - h.psi_m[k];
      if (depth <= 0) continue;
      const PsiPoseDerivatives d = EvaluatePsiPoseDerivatives(
          model.hull_shape(), model.PoseOf(after.q), h.points_m[k].x(), h.points_m[k].y());
      m.wet.push_back({i, area[i] / h.samples_per_cell, depth, h.psi_m[k], h.grad_psi[k].x(),
                       h.grad_psi[k].y(), h.points_m[k].x(), d.dpsi_dpose, d.dgradient_dpose});
    }
  }
  return fs;
}

ScullStateVector ScullStepLinearization::Zero() const {
  ScullStateVector v;
  if (impl_->drive) v.crew_drive = Eigen::VectorXd::Zero(impl_->drive->size());
  if (!impl_->flow) return v;
  const FlowStepInputs z = impl_->flow->ZeroInputs();
  v.u_m_s = z.u_m_s;
  v.head_m = z.head_m;
  v.eta_m = z.eta_m;
  v.w_m_s = z.w_m_s;
  return v;
}

void ScullStepLinearization::Tangent(const ScullStateVector& d, const ScullParameterVector& dp,
                                     ScullStateVector* out) const {
  const Impl& m = *impl_;
  const ScullState& b = *m.before;
  const double dt = m.dt, tb = m.theta_b;
  // 1. Explicit wrench: oars (turned by phi^n), air drag, known flow part.
  const double u = (b.q[0] - b.q_old[0]) / dt, du = (d.q[0] - d.q_old[0]) / dt;
  const double fx = m.oar_fx, phi = b.q[2];
  Vec3 dw_fixed(-std::sin(phi) * fx * d.q[2] - 2 * m.air_coefficient * std::abs(u) * du,
                std::cos(phi) * fx * d.q[2], 0.0);
  if (m.flow) {
    const Eigen::Vector2d f_old = b.flow_wrench_old.force_N;
    const Eigen::Vector2d arm = b.q_old.head<2>() - b.q.head<2>();
    const Eigen::Vector2d darm = d.q_old.head<2>() - d.q.head<2>();
    const Eigen::Vector2d df_old = d.flow_wrench_old.head<2>();
    dw_fixed += (1 - 2 * tb) * d.flow_wrench;
    dw_fixed.head<2>() += tb * df_old;
    dw_fixed[2] += tb * (d.flow_wrench_old[2] + Cross2(darm, f_old) + Cross2(arm, df_old));
  }
  // Prescribed oars: every oar force scales with it; dynamic oars: the
  // target power moves the force scales at the catches (the drive's c)
  // and m.oar_wrench is zero.
  dw_fixed += dp.oar_force_scale * m.oar_wrench;
  const Vec3 dfriction(dp.ittc_a, dp.ittc_b, dp.form_factor_k);
  // The crew parameters' part of each residual.
  const bool with_crew = m.crew && dp.crew.size() > 0;
  Vec3 crew_pred = with_crew ? Vec3(m.predictor_crew * dp.crew) : Vec3::Zero();
  Vec3 crew_coupled = with_crew && m.flow ? Vec3(m.coupled_crew * dp.crew) : Vec3::Zero();
  // Dynamic oars: the drive's state and its response through the pins'
  // speed (surge-only: the predictor's residual is the step's).
  const Eigen::VectorXd dz = m.drive ? m.DriveOf(d) : Eigen::VectorXd();
  if (m.drive) {
    crew_pred += (m.flow ? m.dyn_pred : m.dyn).Rhs(d.q, dz, dp.oar_force_scale);
    if (m.flow) crew_coupled += m.dyn.Rhs(d.q, dz, dp.oar_force_scale);
  }
  if (!m.flow) {
    // Surge-only: the body's solve is the step; no flow, no wrench carried.
    const BodyResidualPartials& p = m.predictor;
    *out = Zero();
    out->q_old = d.q;
    out->q = -m.predictor_lu.solve(p.q * d.q + p.q_old * d.q_old + p.wrench * dw_fixed +
                                   p.area * d.wetted_area_m2 + p.friction * dfriction + crew_pred);
    if (m.drive) out->crew_drive = m.dyn.Next(d.q, out->q, dz, dp.oar_force_scale);
    if (m.drive && with_crew) out->crew_drive += m.dyn.p * dp.crew;
    out->wetted_area_m2 = d.wetted_area_m2;
    out->frame_velocity_m_s = d.frame_velocity_m_s;
    return;
  }
  // 2. Predictor and the frame's velocity.
  const BodyResidualPartials& p = m.predictor;
  const Vec3 dq0 = -m.predictor_lu.solve(p.q * d.q + p.q_old * d.q_old +
                                         p.wrench * (dw_fixed + tb * d.flow_wrench) +
                                         p.area * d.wetted_area_m2 + p.friction * dfriction +
                                         crew_pred);
  const double dv_new = m.boat_fixed ? (dq0[0] - d.q[0]) / dt : 0.0;
  // 3. The coupled solve.
  const BodyResidualPartials& c = m.coupled;
  const Vec3 r_in = c.q * d.q + c.q_old * d.q_old + c.wrench * dw_fixed +
                   c.area * d.wetted_area_m2 + c.friction * dfriction + crew_coupled;
  const Eigen::Vector2d d_origin(m.boat_fixed ? 0.0 : d.q[0], d.q[1]);
  FlowStepInputs in = m.flow->ZeroInputs();
  in.u_m_s = d.u_m_s;
  in.head_m = d.head_m;
  in.eta_m = d.eta_m;
  if (in.w_m_s.size() && d.w_m_s.size()) in.w_m_s = d.w_m_s;
  in.frame_velocity_old_m_s = {m.boat_fixed ? d.frame_velocity_m_s : 0.0, 0.0};
  in.frame_velocity_new_m_s = {dv_new, 0.0};
  in.chezy_m05_s = dp.chezy_m05_s;
  for (int a = 0; a < m.m(); ++a) in.body_rhs[a] = -r_in[m.dofs[a]];
  in.body_rhs += m.origin_rows * d_origin;
  FlowStepOutputs fo;
  m.flow->Tangent(in, &fo);
  Vec3 dq_new = Vec3::Zero();
  for (int a = 0; a < m.m(); ++a) dq_new[m.dofs[a]] = fo.body_dofs[a];
  // 4. Flow wrench and wetted area at t^{n+1}.
  Vec3 dw_new;
  double darea = 0.0;
  m.WetTangent(fo, dq_new, &dw_new, &darea);
  out->q_old = d.q;
  out->q = dq_new;
  if (m.drive) out->crew_drive = m.dyn.Next(d.q, dq_new, dz, dp.oar_force_scale);
  if (m.drive && with_crew) out->crew_drive += m.dyn.p * dp.crew;
  out->flow_wrench_old = d.flow_wrench;
  out->flow_wrench = dw_new;
  out->wetted_area_m2 = darea;
  out->frame_velocity_m_s = dv_new;
  out->u_m_s = fo.u_m_s;
  out->head_m = fo.head_m;
  out->eta_m = fo.eta_m;
  out->w_m_s = fo.w_m_s;
}

// pbar->crew += partials^T residual_bar.
static void AddCrewAdjoint(const CrewLinearization* crew, const Eigen::MatrixXd& partials,
                           const Vec3& residual_bar, ScullParameterVector* pbar) {
  if (!crew) return;
  if (pbar->crew.size() == 0) pbar->crew = Eigen::VectorXd::Zero(crew->num_parameters());
  pbar->crew += partials.transpose() * residual_bar;
}

void ScullStepLinearization::Adjoint(const ScullStateVector& bar, ScullStateVector* out,
                                     ScullParameterVector* pbar) const {
  const Impl& m = *impl_;
  const ScullState& b = *m.before;
  const double dt = m.dt, tb = m.theta_b;
  *out = Zero();
  // Dynamic oars: z^{n+1}'s adjoint through the pins' speed and the drive's
  // step (DriveResponse::Next transposed).
  Eigen::VectorXd z_bar, dz_bar;
  double u_bar = 0;
  if (m.drive) {
    z_bar = m.DriveOf(bar);
    u_bar = m.dyn.b.dot(z_bar);
    dz_bar = m.dyn.a.transpose() * z_bar;
    pbar->oar_force_scale += m.dyn.c.dot(z_bar);
    if (m.crew) {
      if (pbar->crew.size() == 0) pbar->crew = Eigen::VectorXd::Zero(m.crew->num_parameters());
      pbar->crew += m.dyn.p.transpose() * z_bar;
    }
  }
  if (!m.flow) {
    // Surge-only: the body's solve is the step.
    const BodyResidualPartials& p = m.predictor;
    const Vec3 mu = m.predictor_lu.transpose().solve(m.drive ? Vec3(bar.q + m.dyn.g_new * u_bar)
                                                             : bar.q);
    out->q = bar.q_old - p.q.transpose() * mu;
    if (m.drive) {
      out->q += m.dyn.g_q * u_bar;
      pbar->oar_force_scale += m.dyn.AddRhsAdjoint(-mu, &out->q, &dz_bar);
      out->crew_drive = dz_bar;
    }
    out->q_old = -p.q_old.transpose() * mu;
    out->wetted_area_m2 = bar.wetted_area_m2 - p.area.dot(mu);
    out->frame_velocity_m_s = bar.frame_velocity_m_s;
    const Vec3 friction_bar = -p.friction.transpose() * mu;
    AddCrewAdjoint(m.crew, m.predictor_crew, -mu, pbar);
    pbar->ittc_a += friction_bar[0];
    pbar->ittc_b += friction_bar[1];
    pbar->form_factor_k += friction_bar[2];
    const Vec3 w_bar = -p.wrench.transpose() * mu;
    pbar->oar_force_scale += m.oar_wrench.dot(w_bar);
    ExplicitWrenchAdjoint(b, m.oar_fx, m.air_coefficient, dt, w_bar, out);
    return;
  }
  // 4. Flow wrench and wetted area at t^{n+1}.
  FlowStepOutputs fo_bar = m.flow->ZeroOutputs();
  fo_bar.u_m_s = bar.u_m_s;
  fo_bar.head_m = bar.head_m;
  fo_bar.eta_m = bar.eta_m;
  if (fo_bar.w_m_s.size() && bar.w_m_s.size()) fo_bar.w_m_s = bar.w_m_s;
  Vec3 dq_new_bar = bar.q;
  m.WetAdjoint(bar.flow_wrench, bar.wetted_area_m2, &fo_bar, &dq_new_bar);
  if (m.drive) {
    dq_new_bar += m.dyn.g_new * u_bar;
    out->q += m.dyn.g_q * u_bar;
  }
  // 3. The coupled solve.
  fo_bar.body_dofs = Eigen::VectorXd::Zero(m.m());
  for (int a = 0; a < m.m(); ++a) fo_bar.body_dofs[a] = dq_new_bar[m.dofs[a]];
  FlowStepInputs in_bar;
  m.flow->Adjoint(fo_bar, &in_bar);
  out->u_m_s = in_bar.u_m_s;
  out->head_m = in_bar.head_m;
  out->eta_m = in_bar.eta_m;
  out->w_m_s = in_bar.w_m_s;
  pbar->chezy_m05_s += in_bar.chezy_m05_s;
  if (m.boat_fixed) out->frame_velocity_m_s += in_bar.frame_velocity_old_m_s.x();
  // V^{n+1} drives the flow and is the state's frame velocity.
  const double dv_new_bar =
      m.boat_fixed ? in_bar.frame_velocity_new_m_s.x() + bar.frame_velocity_m_s : 0.0;
  const Eigen::Vector2d d_origin_bar = m.origin_rows.transpose() * in_bar.body_rhs;
  if (!m.boat_fixed) out->q[0] += d_origin_bar.x();
  out->q[1] += d_origin_bar.y();
  Vec3 r_in_bar = Vec3::Zero();
  for (int a = 0; a < m.m(); ++a) r_in_bar[m.dofs[a]] = -in_bar.body_rhs[a];
  const BodyResidualPartials& c = m.coupled;
  out->q += c.q.transpose() * r_in_bar;
  out->q_old += c.q_old.transpose() * r_in_bar;
  Vec3 dw_fixed_bar = c.wrench.transpose() * r_in_bar;
  out->wetted_area_m2 += c.area.dot(r_in_bar);
  Vec3 friction_bar = c.friction.transpose() * r_in_bar;
  AddCrewAdjoint(m.crew, m.coupled_crew, r_in_bar, pbar);
  if (m.drive) pbar->oar_force_scale += m.dyn.AddRhsAdjoint(r_in_bar, &out->q, &dz_bar);
  // 2. Predictor and the frame's velocity.
  Vec3 dq0_bar = Vec3::Zero();
  dq0_bar[0] = dv_new_bar / dt;
  out->q[0] -= dv_new_bar / dt;
  const BodyResidualPartials& p = m.predictor;
  const Vec3 mu = m.predictor_lu.transpose().solve(dq0_bar);
  out->q -= p.q.transpose() * mu;
  out->q_old -= p.q_old.transpose() * mu;
  const Vec3 dwp_bar = -p.wrench.transpose() * mu;
  out->wetted_area_m2 -= p.area.dot(mu);
  friction_bar -= p.friction.transpose() * mu;
  AddCrewAdjoint(m.crew, m.predictor_crew, -mu, pbar);
  if (m.drive) {
    pbar->oar_force_scale += m.dyn_pred.AddRhsAdjoint(-mu, &out->q, &dz_bar);
    out->crew_drive = dz_bar;
  }
  pbar->ittc_a += friction_bar[0];
  pbar->ittc_b += friction_bar[1];
  pbar->form_factor_k += friction_bar[2];
  dw_fixed_bar += dwp_bar;
  pbar->oar_force_scale += m.oar_wrench.dot(dw_fixed_bar);
  out->flow_wrench += tb * dwp_bar;
  // 1. Explicit wrench.
  ExplicitWrenchAdjoint(b, m.oar_fx, m.air_coefficient, dt, dw_fixed_bar, out);
  out->flow_wrench += (1 - 2 * tb) * dw_fixed_bar;
  const Eigen::Vector2d f_old = b.flow_wrench_old.force_N;
  const Eigen::Vector2d arm = b.q_old.head<2>() - b.q.head<2>();
  out->flow_wrench_old.head<2>() += tb * dw_fixed_bar.head<2>();
  out->flow_wrench_old[2] += tb * dw_fixed_bar[2];
  // Cross2(darm, f_old) + Cross2(arm, df_old), times tb dw_fixed_bar[2].
  const double mb = tb * dw_fixed_bar[2];
  const Eigen::Vector2d darm_bar(mb * f_old.y(), -mb * f_old.x());
  out->flow_wrench_old.head<2>() += Eigen::Vector2d(-mb * arm.y(), mb * arm.x());
  out->q_old.head<2>() += darm_bar;
  out->q.head<2>() -= darm_bar;
  // The levels' shift: q_old^{n+1} = q^n, W_old^{n+1} = W^n.
  out->q += bar.q_old;
  out->flow_wrench += bar.flow_wrench_old;
}

}  // namespace rowflow::adjoint
