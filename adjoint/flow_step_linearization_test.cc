// Tangent and adjoint of one hydrostatic step with the hull pressing on the
// water (adjoint/flow_step_linearization.h): against central differences of
// whole forward steps, and the dot-product test between the two. The case
// exercises every differentiated part at once: a boat-fixed frame that
// accelerates (frame force, exterior velocity), open Flather boundaries and
// a sponge, two layers with vertical viscosity, Chezy friction, horizontal
// viscosity, subgrid Psi samples (Q = 4), both one and two passes of the
// elevation solve, and the step with and without the non-hydrostatic
// correction (w^n an input and w^{n+1} an output with it).
#include "adjoint/flow_step_linearization.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <functional>
#include <random>

#include "adjoint/hull_coupling_linearization.h"
#include "tests/test_support.h"

namespace rowflow::adjoint {
namespace {

std::string CaseToml(int surface_iterations, const std::string& pressure = "hydrostatic",
                     const std::string& scheme = "smoothing") {
  // scheme: flow.semi_lagrangian, or that and flow.explicit_flux_velocity
  // as "maccormack/advected".
  const size_t slash = scheme.find('/');
  const std::string semi_lagrangian = scheme.substr(0, slash);
  const std::string explicit_flux = slash == std::string::npos ? "edge" : scheme.substr(slash + 1);
  return fmt::format(R"(
frame = "boat_fixed"
[mesh]
x_min_m = -4.0
x_max_m = 4.0
y_min_m = -2.0
y_max_m = 2.0
spacing_m = 0.3
west = "open"
east = "open"
[flow]
depth_m = 1.5
num_layers = 2
vertical_viscosity_m2_s = 1e-3
horizontal_viscosity_m2_s = 5e-3
chezy_m05_s = 30.0
sponge_width_m = 1.0
surface_iterations = {}
pressure = "{}"
semi_lagrangian = "{}"
explicit_flux_velocity = "{}"
nonhydrostatic_tolerance = 1e-13
[hull]
shape = "semi_ellipsoid"
length_m = 2.0
breadth_m = 0.6
height_m = 0.3
subgrid_refinement = 2
[motion]
z_m = 0.2
speed_m_s = 1.5
ramp_time_s = 2.0
pitch_deg = 1.0
[time]
dt_s = 0.02
end_time_s = 1.0
)", surface_iterations, pressure, semi_lagrangian, explicit_flux);
}

const Eigen::Rotation2Dd kOblique(20 * M_PI / 180);

// The frame's motion over the step t0 -> t1, 20 degrees off the x axis:
// along x the undisturbed stream carries the foot points of the lattice's
// x-aligned edges along those edges, where the P1 velocity's gradient jumps
// and the step is only one-sidedly differentiable in u (README, smoothness).
FrameMotion ObliqueFrame(const FlowCase& fc, double t0, double t1) {
  return {kOblique * fc.FrameVelocity(t0), kOblique * fc.FrameVelocity(t1)};
}

// Half a second of the hull accelerating from rest: waves, currents and a
// pressed region to linearize about.
FlowState WarmedUpState(FlowCase& fc) {
  const double dt = fc.config().time.dt_s;
  HullSamples hull0;
  FlowState state = fc.InitialState(&hull0);
  for (int n = 0; n < 25; ++n) {
    const double t0 = state.time_s, t1 = t0 + dt;
    HullSamples hull;
    fc.SampleHullAt(t1, &hull);
    StepDiagnostics diag;
    EXPECT_TRUE(fc.step().Advance(dt, &hull, ObliqueFrame(fc, t0, t1), &state, &diag)) << diag.message;
  }
  return state;
}

// The step's outputs; w^{n+1} only with the correction (prognostic there).
FlowStepOutputs Outputs(const FlowState& s) {
  return {s.u_m_s, s.head_m, s.eta_m, s.q_m2_s2.size() ? s.w_m_s : Eigen::MatrixXd(), {}};
}

double MatrixDot(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.size() ? (a.array() * b.array()).sum() : 0.0;
}
double Dot(const FlowStepOutputs& a, const FlowStepOutputs& b) {
  return MatrixDot(a.u_m_s, b.u_m_s) + a.head_m.dot(b.head_m) + a.eta_m.dot(b.eta_m) +
         MatrixDot(a.w_m_s, b.w_m_s) + a.body_dofs.dot(b.body_dofs);
}
double Dot(const FlowStepInputs& a, const FlowStepInputs& b) {
  return MatrixDot(a.u_m_s, b.u_m_s) + MatrixDot(a.w_m_s, b.w_m_s) + a.head_m.dot(b.head_m) +
         a.eta_m.dot(b.eta_m) + a.psi_m.dot(b.psi_m) +
         a.frame_velocity_old_m_s.dot(b.frame_velocity_old_m_s) +
         a.frame_velocity_new_m_s.dot(b.frame_velocity_new_m_s) + a.chezy_m05_s * b.chezy_m05_s +
         a.body_rhs.dot(b.body_rhs);
}
FlowStepOutputs Combine(double a, const FlowStepOutputs& x, double b, const FlowStepOutputs& y) {
  return {a * x.u_m_s + b * y.u_m_s, a * x.head_m + b * y.head_m, a * x.eta_m + b * y.eta_m,
          a * x.w_m_s + b * y.w_m_s, a * x.body_dofs + b * y.body_dofs};
}

// The forward step (with the body, when there is one) at the inputs moved by
// e * d.
using PerturbedStep = std::function<FlowStepOutputs(const FlowStepInputs& d, double e)>;

// Central differences of whole steps, one input group at a time (so that a
// failure names the part), at eps and eps / 2: while the frozen choices
// hold, the difference's error falls 4x per halving, so the tangent is its
// limit and not merely close to it; their Richardson extrapolation
// (4 D(eps/2) - D(eps)) / 3 agrees with it to 1e-6. Then the dot-product
// test <J d, w> = <d, J^T w> for random d, w, to 1e-10.
void CheckLinearization(const std::string& name, const FlowStepLinearization& lin,
                        const PerturbedStep& step) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  auto fill = [&](auto& x, double scale) {
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = scale * uni(rng);
  };
  // A random direction with entries of each input's own scale.
  FlowStepInputs d = lin.ZeroInputs();
  fill(d.u_m_s, 0.02);
  fill(d.head_m, 2e-3);
  fill(d.eta_m, 2e-3);
  fill(d.psi_m, 2e-3);
  d.frame_velocity_old_m_s = {0.05, 0.01};
  d.frame_velocity_new_m_s = {0.08, -0.01};
  // Friction changes a step's outputs by a few parts in 1e4: a larger
  // direction keeps its differences above the solver's round-off.
  d.chezy_m05_s = 50.0;
  fill(d.body_rhs, 0.02);
  fill(d.w_m_s, 0.01);
  const double eps = 2e-3;
  for (const std::string group : {"u", "head", "eta", "w", "psi", "V_old", "V_new", "chezy", "body"}) {
    FlowStepInputs dir = lin.ZeroInputs();
    if (group == "u") dir.u_m_s = d.u_m_s;
    if (group == "head") dir.head_m = d.head_m;
    if (group == "eta") dir.eta_m = d.eta_m;
    if (group == "psi") dir.psi_m = d.psi_m;
    if (group == "V_old") dir.frame_velocity_old_m_s = d.frame_velocity_old_m_s;
    if (group == "V_new") dir.frame_velocity_new_m_s = d.frame_velocity_new_m_s;
    if (group == "chezy") dir.chezy_m05_s = d.chezy_m05_s;
    if (group == "w") {
      if (d.w_m_s.size() == 0) continue;
      dir.w_m_s = d.w_m_s;
    }
    if (group == "body") {
      if (d.body_rhs.size() == 0) continue;
      dir.body_rhs = d.body_rhs;
    }
    FlowStepOutputs t;
    lin.Tangent(dir, &t);
    auto difference = [&](double e) { return Combine(0.5 / e, step(dir, e), -0.5 / e, step(dir, -e)); };
    const FlowStepOutputs d1 = difference(eps), d2 = difference(eps / 2);
    const FlowStepOutputs extrapolated = Combine(4.0 / 3, d2, -1.0 / 3, d1);
    auto error = [&](const FlowStepOutputs& fd) {
      const FlowStepOutputs r = Combine(1.0, fd, -1.0, t);
      return std::sqrt(Dot(r, r) / Dot(t, t));
    };
    const double e1 = error(d1), e2 = error(d2), er = error(extrapolated);
    fmt::print("{}, d{:<6}: |FD - tangent| / |tangent| = {:.2e} (eps), {:.2e} (eps/2), ratio "
               "{:.2f}, extrapolated {:.2e}\n",
               name, group, e1, e2, e1 / e2, er);
    EXPECT_LT(er, 1e-6) << name << " " << group;
    // Below about 1e-7 the differences' round-off (the solvers' 1e-13
    // tolerances over eps) takes over from their truncation error.
    if (e2 > 1e-7) {
      EXPECT_GT(e1 / e2, 3.0) << name << " " << group;
    }
  }
  FlowStepOutputs tangent, w = lin.ZeroOutputs();
  lin.Tangent(d, &tangent);
  fill(w.u_m_s, 1.0);
  fill(w.head_m, 1.0);
  fill(w.eta_m, 1.0);
  fill(w.body_dofs, 100.0);
  fill(w.w_m_s, 1.0);
  FlowStepInputs adj;
  lin.Adjoint(w, &adj);
  const double lhs = Dot(tangent, w), rhs = Dot(d, adj);
  fmt::print("{}: dot-product test <J d, w> = {:.15e}, <d, J^T w> = {:.15e}, rel {:.2e}\n", name,
             lhs, rhs, std::abs(lhs - rhs) / std::abs(lhs));
  EXPECT_LT(std::abs(lhs - rhs), 1e-10 * std::abs(lhs)) << name;
}

// The forward step's own inputs moved by e * d, on a fresh step object with
// the perturbed Chezy coefficient.
struct MovedInputs {
  HydrostaticStep step;
  FlowState state;
  FrameMotion frame;
  MovedInputs(const FlowCase& fc, const FlowOptions& flow, const FlowState& s, const FrameMotion& f,
              const FlowStepInputs& d, double e)
      : step(fc.mesh(), WithChezy(flow, flow.chezy_m05_s + e * d.chezy_m05_s), fc.config().contact),
        state(s),
        frame(f) {
    state.u_m_s += e * d.u_m_s;
    state.head_m += e * d.head_m;
    state.eta_m += e * d.eta_m;
    if (d.w_m_s.size()) state.w_m_s += e * d.w_m_s;
    frame.velocity_old_m_s += e * d.frame_velocity_old_m_s;
    frame.velocity_new_m_s += e * d.frame_velocity_new_m_s;
  }
  static FlowOptions WithChezy(FlowOptions o, double c) {
    o.chezy_m05_s = c;
    return o;
  }
};

// (passes of the elevation solve, flow.pressure, flow.semi_lagrangian)
class FlowStepLinearizationTest
    : public ::testing::TestWithParam<std::tuple<int, std::string, std::string>> {};

TEST_P(FlowStepLinearizationTest, TangentMatchesDifferencesAndAdjointIsItsTranspose) {
  const auto [passes, pressure, scheme] = GetParam();
  FlowCase fc(testing::CaseFromToml(CaseToml(passes, pressure, scheme)));
  const double dt = fc.config().time.dt_s;
  const FlowState state = WarmedUpState(fc);
  const double t0 = state.time_s, t1 = t0 + dt;
  HullSamples hull;
  fc.SampleHullAt(t1, &hull);
  const FrameMotion frame = ObliqueFrame(fc, t0, t1);
  ASSERT_GT(frame.velocity_new_m_s.x(), frame.velocity_old_m_s.x());

  // The forward step with its trace, and the linearization there.
  FlowState after = state;
  FlowStepTrace trace;
  StepDiagnostics diag;
  ASSERT_TRUE(fc.step().Advance(dt, &hull, frame, &after, &diag, &state.head_m, nullptr, &trace))
      << diag.message;
  int pressed = 0;
  for (double l : after.lambda_m2_s2) pressed += l > 0;
  ASSERT_GT(pressed, 5) << "the hull must press on the water";
  FlowStepLinearization lin(fc.step());
  const FlowLinearizationSummary ls = lin.Linearize(dt, state, &hull, frame, trace);
  ASSERT_TRUE(ls.ok) << ls.message;
  EXPECT_EQ(ls.factorizations + ls.borrowed_factors, passes);
  fmt::print("{}, {}, passes {}: degenerate samples {}, pressed cells {}\n", pressure, scheme, passes,
             ls.degenerate_samples, pressed);
  CheckLinearization(fmt::format("{}, {}, passes {}", pressure, scheme, passes), lin,
                     [&](const FlowStepInputs& d, double e) {
                       MovedInputs in(fc, fc.step().options(), state, frame, d, e);
                       HullSamples moved = hull;
                       for (size_t q = 0; q < moved.psi_m.size(); ++q) moved.psi_m[q] += e * d.psi_m[q];
                       StepDiagnostics dg;
                       EXPECT_TRUE(in.step.Advance(dt, &moved, in.frame, &in.state, &dg, &state.head_m))
                           << dg.message;
                       return Outputs(in.state);
                     });
}

// The coupled body (heave and pitch) solved with the elevation, to
// convergence: a synthetic linear body R(q) = K_b (q - q_ref) - r_ext,
// pressed by the hull's pressure through the same Psi and arms as the
// scull's (adjoint/hull_coupling_linearization.h). body_rhs moves r_ext
// (R_in d(in) = -d r_ext); psi shifts the constraint's samples, the arms
// are the hull's.
class CoupledBodyTest : public ::testing::TestWithParam<std::string> {};

TEST_P(CoupledBodyTest, MatchesDifferencesAndAdjointIsItsTranspose) {
  FlowCase fc(testing::CaseFromToml(CaseToml(1, GetParam())));
  const double dt = fc.config().time.dt_s, theta_b = 0.25;
  const HullShape& shape = *fc.hull_shape();
  const FlowState state = WarmedUpState(fc);
  const double t0 = state.time_s, t1 = t0 + dt;
  const FrameMotion frame = ObliqueFrame(fc, t0, t1);
  const HullPose pose_ref = fc.PoseInFrame(t1);
  const std::vector<int> dofs = {1, 2};
  const Eigen::Vector2d q_ref(pose_ref.z_m, pose_ref.pitch_rad), origin(pose_ref.x_m, pose_ref.z_m);
  Eigen::Matrix2d k_body;
  k_body << 150.0, 10.0, 10.0, 80.0;  // kg m, kg m^2 per unit displacement
  const Eigen::Vector2d r_ext(0.05, -0.02);
  const double ps = fc.config().flow.density_kg_m3 * fc.config().flow.gravity_m_s2 * theta_b * dt * dt;
  HullSamples predicted;
  fc.SampleHullAt(t1, &predicted);
  auto pose_at = [&](const Eigen::Vector2d& q) {
    HullPose p = pose_ref;
    p.z_m = q[0];
    p.pitch_rad = q[1];
    return p;
  };
  // Converged past the default 1e-7 (whose last Newton step leaves a
  // relative 1e-9 in the derivatives: the solution still depends on the
  // point of the last linearization to that order).
  const double relinearize_tolerance = 1e-11;
  auto coupled_step = [&](const FlowStepInputs& d, double e, FlowStepTrace* trace) {
    MovedInputs in(fc, fc.step().options(), state, frame, d, e);
    const Eigen::Vector2d load = r_ext + e * (d.body_rhs.size() ? Eigen::Vector2d(d.body_rhs)
                                                                 : Eigen::Vector2d::Zero());
    HullSamples samples = predicted, renewed = predicted;
    auto linearize = [&](const Eigen::Vector2d& q, std::vector<double>* psi, BodyCoupling* c) {
      ResampleHull(shape, pose_at(q), &renewed);
      *psi = renewed.psi_m;
      for (size_t k = 0; k < psi->size(); ++k) (*psi)[k] += e * d.psi_m[k];
      const HullCouplingGeometry g = LinearizeHullCoupling(shape, pose_at(q), renewed, dofs, true, origin);
      c->psi_sensitivity.assign(g.psi_sensitivity.size(), 0.0);
      c->force_arm.assign(g.force_arm.size(), 0.0);
      for (Eigen::Index k = 0; k < g.psi_sensitivity.rows(); ++k)
        for (int a = 0; a < 2; ++a) {
          c->psi_sensitivity[k * 2 + a] = g.psi_sensitivity(k, a);
          c->force_arm[k * 2 + a] = g.force_arm(k, a);
        }
      c->jacobian = k_body;
      c->residual0 = k_body * (q - q_ref) - load;
    };
    BodyCoupling body;
    body.num_dofs = 2;
    body.pressure_scale = ps;
    body.relinearize_tolerance = relinearize_tolerance;
    linearize(q_ref, &samples.psi_m, &body);
    body.relinearize = [&](const Eigen::VectorXd& delta, std::vector<double>* psi, BodyCoupling* c) {
      linearize(q_ref + delta, psi, c);
    };
    StepDiagnostics diag;
    EXPECT_TRUE(in.step.Advance(dt, &samples, in.frame, &in.state, &diag, &state.head_m, &body, trace))
        << diag.message;
    FlowStepOutputs out = Outputs(in.state);
    out.body_dofs = q_ref + body.delta;
    return out;
  };

  FlowStepInputs zero;
  zero.u_m_s = Eigen::MatrixXd::Zero(state.u_m_s.rows(), state.u_m_s.cols());
  zero.head_m = zero.eta_m = Eigen::VectorXd::Zero(state.head_m.size());
  zero.psi_m = Eigen::VectorXd::Zero(predicted.psi_m.size());
  if (fc.step().options().nonhydrostatic()) zero.w_m_s = Eigen::MatrixXd::Zero(state.w_m_s.rows(), state.w_m_s.cols());
  FlowStepTrace trace;
  const Eigen::Vector2d q_star = coupled_step(zero, 0.0, &trace).body_dofs;
  fmt::print("coupled body: q* - q_ref = ({:.3e} m, {:.3e} rad)\n", q_star[0] - q_ref[0],
             q_star[1] - q_ref[1]);
  HullSamples at_star = predicted;
  ResampleHull(shape, pose_at(q_star), &at_star);
  const HullCouplingGeometry g = LinearizeHullCoupling(shape, pose_at(q_star), at_star, dofs, true, origin);
  CoupledBodyBlock block;
  block.num_dofs = 2;
  block.psi_sensitivity = g.psi_sensitivity;
  block.force_arm = g.force_arm;
  block.force_arm_derivative = g.force_arm_derivative;
  block.residual_jacobian = k_body;
  block.pressure_scale = ps;
  FlowStepLinearization lin(fc.step());
  const FlowLinearizationSummary ls = lin.Linearize(dt, state, &at_star, frame, trace, &block);
  ASSERT_TRUE(ls.ok) << ls.message;
  CheckLinearization("coupled body, " + GetParam(), lin,
                     [&](const FlowStepInputs& d, double e) { return coupled_step(d, e, nullptr); });
}

INSTANTIATE_TEST_SUITE_P(PassesAndPressure, FlowStepLinearizationTest,
                         ::testing::Combine(::testing::Values(1, 2),
                                            ::testing::Values("hydrostatic", "nonhydrostatic"),
                                            ::testing::Values("smoothing")));
// MacCormack's round trip (flow/semi_lagrangian.h), of u and, with the
// correction step, of its vertical velocity; continuity's explicit flux at
// u^n or at the advected velocity (flow_options.h).
INSTANTIATE_TEST_SUITE_P(MacCormack, FlowStepLinearizationTest,
                         ::testing::Combine(::testing::Values(1, 2),
                                            ::testing::Values("hydrostatic", "nonhydrostatic"),
                                            ::testing::Values("maccormack", "maccormack/advected")));
INSTANTIATE_TEST_SUITE_P(Pressure, CoupledBodyTest, ::testing::Values("hydrostatic", "nonhydrostatic"));

TEST(FlowStepLinearization, RefusesTheRigidLidByName) {
  // The experimental rigid lid under the hull is not differentiated: say
  // so, do not return a wrong gradient.
  FlowCase fc(testing::CaseFromToml(R"(
[mesh]
spacing_m = 1.0
[flow]
num_layers = 2
pressure = "nonhydrostatic"
nonhydrostatic_hull = "rigid_lid"
[hull]
enabled = false
[time]
dt_s = 0.05
end_time_s = 1.0
)"));
  try {
    FlowStepLinearization lin(fc.step(), FlowLinearizationOptions{});
    ADD_FAILURE() << "constructed";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("flow.nonhydrostatic_hull = \"rigid_lid\""), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rowflow::adjoint
