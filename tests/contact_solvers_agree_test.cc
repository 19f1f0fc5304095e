// Verification 5: the two constraint solvers, the paper's Uzawa (section
// 2.2) and the semismooth Newton active set, give the same eta and lambda
// on a moving-hull case, to the Uzawa tolerance; the active set needs a
// handful of linear solves per step where Uzawa needs tens to hundreds.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace rowflow {
namespace {

struct Result {
  FlowState state;
  int max_solves = 0, max_triangular = 0;
  double mean_solves = 0, mean_triangular = 0;
};

Result RunWith(const std::string& solver) {
  const std::string toml = fmt::format(R"(
frame = "boat_fixed"
[mesh]
x_min_m = -8.0
x_max_m = 6.0
y_min_m = -4.0
y_max_m = 4.0
spacing_m = 0.25
west = "open"
east = "open"
south = "open"
north = "open"
[flow]
depth_m = 2.0
[hull]
subgrid_refinement = 1
[contact]
solver = "{}"
uzawa_epsilon = 1e-11
max_uzawa_iterations = 100000
[motion]
z_m = 0.33
speed_m_s = 2.0
ramp_time_s = 0.5
heave_amplitude_m = 0.03
heave_period_s = 0.7
[time]
dt_s = 0.02
end_time_s = 1.0
)", solver);
  FlowCase fc(testing::CaseFromToml(toml));
  HullSamples samples;
  Result r;
  r.state = fc.InitialState(&samples);
  int solves = 0, tri = 0, steps = 0;
  EXPECT_TRUE(testing::Advance(fc, &r.state, 50, [&](const FlowState&, const StepDiagnostics& d) {
    EXPECT_TRUE(d.contact.converged) << d.contact.message;
    r.max_solves = std::max(r.max_solves, d.contact.linear_solves);
    r.max_triangular = std::max(r.max_triangular, d.contact.triangular_solves);
    solves += d.contact.linear_solves;
    tri += d.contact.triangular_solves;
    ++steps;
  }));
  r.mean_solves = static_cast<double>(solves) / steps;
  r.mean_triangular = static_cast<double>(tri) / steps;
  return r;
}

TEST(ContactSolvers, UzawaAndActiveSetAgreeOnAMovingHull) {
  const Result a = RunWith("active_set");
  const Result u = RunWith("uzawa");
  const double d_eta = (a.state.eta_m - u.state.eta_m).cwiseAbs().maxCoeff();
  const double d_lambda = (a.state.lambda_m2_s2 - u.state.lambda_m2_s2).cwiseAbs().maxCoeff();
  fmt::print("linear solves per step: active_set mean {:.2f} max {} (triangular solves mean "
             "{:.2f} max {}), uzawa mean {:.1f} max {}; max |d eta| {:.3g} m, "
             "max |d lambda| {:.3g} m^2/s^2\n",
             a.mean_solves, a.max_solves, a.mean_triangular, a.max_triangular, u.mean_solves,
             u.max_solves, d_eta, d_lambda);
  EXPECT_LT(d_eta, 1e-7);
  EXPECT_LT(d_lambda, 1e-6);
  // Finite termination: at most 5 Newton systems per step here.
  EXPECT_LE(a.max_solves, 5);
  EXPECT_GT(u.mean_triangular, 10 * a.mean_triangular);
}

}  // namespace
}  // namespace rowflow
