// Tangent and adjoint of one hydrostatic step with the hull pressing on the
// water (adjoint/flow_step_linearization.h): against central differences of
// whole forward steps, and the dot-product test between the two. The case
// exercises every differentiated part at once: a boat-fixed frame that
// accelerates (frame force, exterior velocity), open Flather boundaries and
// a sponge, two layers with vertical viscosity, Chezy friction, horizontal
// viscosity, subgrid Psi samples (Q = 4) and both one and two passes of the
// elevation solve.
#include "adjoint/flow_step_linearization.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "tests/test_support.h"

namespace rowflow::adjoint {
namespace {

std::string CaseToml(int surface_iterations) {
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
)", surface_iterations);
}

// Everything one step reads, and what it returns.
struct StepPoint {
  FlowState state;
  HullSamples hull;
  FrameMotion frame;
  double chezy = 0;
};

FlowStepOutputs Outputs(const FlowState& s) { return {s.u_m_s, s.head_m, s.eta_m}; }

// The forward step at p + eps * d (d: input perturbation), on a fresh step
// object with the perturbed Chezy coefficient.
FlowStepOutputs Perturbed(const FlowCase& fc, const StepPoint& p, const FlowStepInputs& d,
                          double eps, double dt) {
  FlowOptions flow = fc.step().options();
  flow.chezy_m05_s = p.chezy + eps * d.chezy_m05_s;
  HydrostaticStep step(fc.mesh(), flow, fc.config().contact);
  FlowState s = p.state;
  s.u_m_s += eps * d.u_m_s;
  s.head_m += eps * d.head_m;
  s.eta_m += eps * d.eta_m;
  HullSamples hull = p.hull;
  for (size_t q = 0; q < hull.psi_m.size(); ++q) hull.psi_m[q] += eps * d.psi_m[q];
  FrameMotion frame = p.frame;
  frame.velocity_old_m_s += eps * d.frame_velocity_old_m_s;
  frame.velocity_new_m_s += eps * d.frame_velocity_new_m_s;
  StepDiagnostics diag;
  EXPECT_TRUE(step.Advance(dt, &hull, frame, &s, &diag, &p.state.head_m)) << diag.message;
  return Outputs(s);
}

double Dot(const FlowStepOutputs& a, const FlowStepOutputs& b) {
  return (a.u_m_s.array() * b.u_m_s.array()).sum() + a.head_m.dot(b.head_m) + a.eta_m.dot(b.eta_m);
}
double Dot(const FlowStepInputs& a, const FlowStepInputs& b) {
  return (a.u_m_s.array() * b.u_m_s.array()).sum() + a.head_m.dot(b.head_m) +
         a.eta_m.dot(b.eta_m) + a.psi_m.dot(b.psi_m) +
         a.frame_velocity_old_m_s.dot(b.frame_velocity_old_m_s) +
         a.frame_velocity_new_m_s.dot(b.frame_velocity_new_m_s) + a.chezy_m05_s * b.chezy_m05_s;
}

class FlowStepLinearizationTest : public ::testing::TestWithParam<int> {};

TEST_P(FlowStepLinearizationTest, TangentMatchesDifferencesAndAdjointIsItsTranspose) {
  FlowCase fc(testing::CaseFromToml(CaseToml(GetParam())));
  const double dt = fc.config().time.dt_s;
  HullSamples hull0;
  StepPoint p;
  p.state = fc.InitialState(&hull0);
  // Half a second of the hull accelerating from rest: waves, currents and a
  // pressed region to linearize about. The frame moves 20 degrees off the
  // x axis: along x the undisturbed stream carries the foot points of the
  // lattice's x-aligned edges along those edges, where the P1 velocity's
  // gradient jumps and the step is only one-sidedly differentiable in u
  // (see the README's smoothness notes).
  const Eigen::Rotation2Dd oblique(20 * M_PI / 180);
  auto frame_at = [&](double t0, double t1) {
    return FrameMotion{oblique * fc.FrameVelocity(t0), oblique * fc.FrameVelocity(t1)};
  };
  for (int n = 0; n < 25; ++n) {
    const double t0 = p.state.time_s, t1 = t0 + dt;
    HullSamples hull;
    fc.SampleHullAt(t1, &hull);
    StepDiagnostics diag;
    ASSERT_TRUE(fc.step().Advance(dt, &hull, frame_at(t0, t1), &p.state, &diag)) << diag.message;
  }
  const double t0 = p.state.time_s, t1 = t0 + dt;
  fc.SampleHullAt(t1, &p.hull);
  p.frame = frame_at(t0, t1);
  p.chezy = fc.config().flow.chezy_m05_s;
  ASSERT_GT(p.frame.velocity_new_m_s.x(), p.frame.velocity_old_m_s.x());

  // The forward step with its trace, and the linearization there.
  FlowState after = p.state;
  FlowStepTrace trace;
  StepDiagnostics diag;
  ASSERT_TRUE(fc.step().Advance(dt, &p.hull, p.frame, &after, &diag, &p.state.head_m, nullptr,
                                &trace))
      << diag.message;
  int pressed = 0;
  for (double l : after.lambda_m2_s2) pressed += l > 0;
  ASSERT_GT(pressed, 5) << "the hull must press on the water";
  {
    const CharacteristicTrace& ct = trace.characteristics;
    int on_edge = 0, total = 0;
    for (size_t path = 0; path + 1 < ct.offset.size(); ++path)
      for (int q = ct.offset[path] + 1; q < ct.offset[path + 1]; ++q) {
        ++total;
        const Eigen::Vector3d b = fc.step().locator().Barycentric(ct.cell[q], ct.point_m[q]);
        on_edge += b.minCoeff() < 1e-9;
      }
    fmt::print("foot points on a cell edge: {} of {}\n", on_edge, total);
  }
  FlowStepLinearization lin(fc.step());
  const FlowLinearizationSummary ls = lin.Linearize(dt, p.state, &p.hull, p.frame, trace);
  ASSERT_TRUE(ls.ok) << ls.message;
  EXPECT_EQ(ls.factorizations, GetParam());

  // A random direction with entries of each input's own scale.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  auto fill = [&](auto& x, double scale) {
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = scale * uni(rng);
  };
  FlowStepInputs d = lin.ZeroInputs();
  fill(d.u_m_s, 0.02);
  fill(d.head_m, 2e-3);
  fill(d.eta_m, 2e-3);
  fill(d.psi_m, 2e-3);
  d.frame_velocity_old_m_s = {0.05, 0.0};
  d.frame_velocity_new_m_s = {0.08, 0.0};
  // Friction changes a step's outputs by a few parts in 1e4: a larger
  // direction keeps its differences above the solver's round-off.
  d.chezy_m05_s = 50.0;

  // Central differences of whole steps, one input group at a time (so that
  // a failure names the part), at eps and eps / 2: while the frozen choices
  // hold, the difference's error falls 4x per halving, so the tangent is its
  // limit and not merely close to it; their Richardson extrapolation
  // (4 D(eps/2) - D(eps)) / 3 agrees with it to 1e-6.
  auto difference = [&](const FlowStepInputs& dir, double e) {
    const FlowStepOutputs plus = Perturbed(fc, p, dir, e, dt), minus = Perturbed(fc, p, dir, -e, dt);
    FlowStepOutputs fd;
    fd.u_m_s = (plus.u_m_s - minus.u_m_s) / (2 * e);
    fd.head_m = (plus.head_m - minus.head_m) / (2 * e);
    fd.eta_m = (plus.eta_m - minus.eta_m) / (2 * e);
    return fd;
  };
  auto error = [](const FlowStepOutputs& fd, const FlowStepOutputs& t) {
    const double num = (fd.u_m_s - t.u_m_s).squaredNorm() + (fd.head_m - t.head_m).squaredNorm() +
                       (fd.eta_m - t.eta_m).squaredNorm();
    return std::sqrt(num / Dot(t, t));
  };
  const std::vector<std::string> groups = {"u", "head", "eta", "psi", "V_old", "V_new", "chezy"};
  const double eps = 2e-3;
  for (const std::string& group : groups) {
    FlowStepInputs dir = lin.ZeroInputs();
    if (group == "u") dir.u_m_s = d.u_m_s;
    if (group == "head") dir.head_m = d.head_m;
    if (group == "eta") dir.eta_m = d.eta_m;
    if (group == "psi") dir.psi_m = d.psi_m;
    if (group == "V_old") dir.frame_velocity_old_m_s = d.frame_velocity_old_m_s;
    if (group == "V_new") dir.frame_velocity_new_m_s = d.frame_velocity_new_m_s;
    if (group == "chezy") dir.chezy_m05_s = d.chezy_m05_s;
    FlowStepOutputs t;
    lin.Tangent(dir, &t);
    const FlowStepOutputs d1 = difference(dir, eps), d2 = difference(dir, eps / 2);
    FlowStepOutputs extrapolated;
    extrapolated.u_m_s = (4 * d2.u_m_s - d1.u_m_s) / 3;
    extrapolated.head_m = (4 * d2.head_m - d1.head_m) / 3;
    extrapolated.eta_m = (4 * d2.eta_m - d1.eta_m) / 3;
    const double e1 = error(d1, t), e2 = error(d2, t), er = error(extrapolated, t);
    fmt::print("passes {}, d{:<6}: |FD - tangent| / |tangent| = {:.2e} (eps), {:.2e} (eps/2), "
               "ratio {:.2f}, extrapolated {:.2e}\n",
               GetParam(), group, e1, e2, e1 / e2, er);
    EXPECT_LT(er, 1e-6) << group;
    // Round-off takes over below about 1e-9.
    if (e2 > 1e-9) {
      EXPECT_GT(e1 / e2, 3.0) << group;
    }
  }
  fmt::print("passes {}: degenerate samples {}, pressed cells {}\n", GetParam(),
             ls.degenerate_samples, pressed);
  FlowStepOutputs tangent;
  lin.Tangent(d, &tangent);

  // Dot-product test: <J d, w> = <d, J^T w> for a random w.
  FlowStepOutputs w = lin.ZeroOutputs();
  fill(w.u_m_s, 1.0);
  fill(w.head_m, 1.0);
  fill(w.eta_m, 1.0);
  FlowStepInputs adj;
  lin.Adjoint(w, &adj);
  const double lhs = Dot(tangent, w), rhs = Dot(d, adj);
  fmt::print("passes {}: dot-product test <J d, w> = {:.15e}, <d, J^T w> = {:.15e}, rel {:.2e}\n",
             GetParam(), lhs, rhs, std::abs(lhs - rhs) / std::abs(lhs));
  EXPECT_LT(std::abs(lhs - rhs), 1e-10 * std::abs(lhs));
}

INSTANTIATE_TEST_SUITE_P(Passes, FlowStepLinearizationTest, ::testing::Values(1, 2));

}  // namespace
}  // namespace rowflow::adjoint
