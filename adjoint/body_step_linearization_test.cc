// The body step's tangent and adjoint: partial Jacobians against central
// differences of the residual, the tangent against differences of whole
// Newton solves, and the dot-product test between tangent and adjoint, with
// the crew moving and with a degree of freedom held fixed.
#include "adjoint/body_step_linearization.h"

#include <gtest/gtest.h>

#include "solver/body/crew.h"
#include "solver/body/momentum_residual.h"

namespace rowflow::adjoint {
namespace {

struct Setup {
  CrewOptions crew_options;
  std::vector<PointMass> c0, c1, c2;
  BodyStepInput in;
  Eigen::Vector3d wrench;
};

Setup MakeSetup() {
  Setup s;
  for (int i = 0; i < 2; ++i) {
    RowerBody r;
    r.seat_x_m = 1.0 - 1.4 * i;
    s.crew_options.rowers.push_back(r);
  }
  const Crew crew(s.crew_options);
  const double t = 0.4, dt = 0.01;
  s.c0 = crew.StateAt(t - dt).masses;
  s.c1 = crew.StateAt(t).masses;
  s.c2 = crew.StateAt(t + dt).masses;
  s.in.dt_s = dt;
  s.in.q_old = {0.0, 0.15, 0.002};
  s.in.q = {0.05, 0.151, 0.0021};
  s.in.crew_old = &s.c0;
  s.in.crew = &s.c1;
  s.in.crew_new = &s.c2;
  // Buoyancy about equal to the weight, some thrust and a pitch moment.
  s.wrench = {180.0, 9.81 * (52 + 180) + 35.0, -40.0};
  s.in.explicit_wrench.force_N = s.wrench.head<2>();
  s.in.explicit_wrench.moment_Nm = s.wrench[2];
  return s;
}

PlanarBody Body(bool pitch_free = true) {
  BoatMassProperties boat;
  boat.mass_kg = 52;
  boat.pitch_inertia_kg_m2 = 700;
  PlanarBodyOptions o;
  o.pitch_free = pitch_free;
  return PlanarBody(boat, {}, o);
}

Eigen::Vector3d SolveWith(const PlanarBody& body, Setup s, const Eigen::Vector3d& q,
                          const Eigen::Vector3d& q_old, const Eigen::Vector3d& w) {
  s.in.q = q;
  s.in.q_old = q_old;
  s.in.q_fixed = q;
  s.in.explicit_wrench.force_N = w.head<2>();
  s.in.explicit_wrench.moment_Nm = w[2];
  s.in.crew_old = &s.c0;
  s.in.crew = &s.c1;
  s.in.crew_new = &s.c2;
  Eigen::Vector3d q_new;
  EXPECT_TRUE(body.Solve(s.in, &q_new).converged);
  return q_new;
}

void CheckStep(bool pitch_free) {
  Setup s = MakeSetup();
  const PlanarBody body = Body(pitch_free);
  s.in.q_fixed = s.in.q;
  const Eigen::Vector3d q_new = SolveWith(body, s, s.in.q, s.in.q_old, s.wrench);
  const BodyStepLinearization l = LinearizeBodyStep(body, s.in, q_new, s.wrench);

  // Partials against central differences of the residual (free rows).
  std::vector<PointMass> a0, a1, a2;
  body.Gather(s.c0, &a0);
  body.Gather(s.c1, &a1);
  body.Gather(s.c2, &a2);
  auto residual = [&](const Eigen::Vector3d& qn, const Eigen::Vector3d& qc,
                      const Eigen::Vector3d& qo, const Eigen::Vector3d& w) {
    return MomentumResidual<double>(700, s.in.dt_s, 9.81, a0, a1, a2, qo, qc, qn, w);
  };
  const double h = 1e-6;
  for (int c = 0; c < 3; ++c) {
    const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(c);
    const Eigen::Vector3d fd_new = (residual(q_new + e, s.in.q, s.in.q_old, s.wrench) -
                                    residual(q_new - e, s.in.q, s.in.q_old, s.wrench)) / (2 * h);
    const Eigen::Vector3d fd_q = (residual(q_new, s.in.q + e, s.in.q_old, s.wrench) -
                                  residual(q_new, s.in.q - e, s.in.q_old, s.wrench)) / (2 * h);
    for (int row = 0; row < 3; ++row) {
      if (!body.dof_free(row)) continue;
      EXPECT_NEAR(l.dr_dq_new(row, c), fd_new[row], 1e-6 * (1 + std::abs(fd_new[row])));
      EXPECT_NEAR(l.dr_dq(row, c), fd_q[row], 1e-6 * (1 + std::abs(fd_q[row])));
    }
  }

  // Tangent against differences of whole solves.
  // With pitch held, pitch stays put at every level.
  const double pitch_scale = pitch_free ? 1.0 : 0.0;
  const Eigen::Vector3d dq(1e-3, -2e-3, 3e-4 * pitch_scale),
      dq_old(-5e-4, 1e-3, -2e-4 * pitch_scale), dw(10.0, -20.0, 5.0);
  const double eps = 1e-3;
  const Eigen::Vector3d plus = SolveWith(body, s, s.in.q + eps * dq, s.in.q_old + eps * dq_old,
                                         s.wrench + eps * dw);
  const Eigen::Vector3d minus = SolveWith(body, s, s.in.q - eps * dq, s.in.q_old - eps * dq_old,
                                          s.wrench - eps * dw);
  const Eigen::Vector3d fd = (plus - minus) / (2 * eps);
  const Eigen::Vector3d tangent = l.Tangent(dq, dq_old, dw);
  EXPECT_LT((tangent - fd).norm(), 1e-6 * fd.norm()) << tangent.transpose() << " vs "
                                                     << fd.transpose();

  // Dot product: <lambda, T (dq, dq_old, dw)> = <A lambda, (dq, dq_old, dw)>.
  const Eigen::Vector3d lambda(0.7, -1.3, 2.1);
  Eigen::Vector3d lq, lqo, lw;
  l.Adjoint(lambda, &lq, &lqo, &lw);
  const double lhs = lambda.dot(l.Tangent(dq, dq_old, dw));
  const double rhs = lq.dot(dq) + lqo.dot(dq_old) + lw.dot(dw);
  EXPECT_NEAR(lhs, rhs, 1e-12 * std::abs(lhs));
}

TEST(BodyStepLinearization, AllDegreesOfFreedomFree) { CheckStep(true); }
TEST(BodyStepLinearization, PitchHeld) { CheckStep(false); }

}  // namespace
}  // namespace rowflow::adjoint
