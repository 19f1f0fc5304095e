// Verification 1: a lake at rest stays at rest, with and without a hull held
// at its hydrostatic equilibrium: max |u| below 1e-10 m/s after 1000 steps,
// depth-averaged and with z-layers that the hull cuts into, hydrostatic and
// with the non-hydrostatic correction.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace rowflow {
namespace {

double MaxSpeedAfter1000Steps(bool hull, int layers, const std::string& solver, int subgrid,
                              const std::string& pressure = "hydrostatic") {
  const std::string toml = fmt::format(R"(
[mesh]
spacing_m = 0.4
[flow]
depth_m = 3.0
num_layers = {}
pressure = "{}"
vertical_viscosity_m2_s = 1e-3
chezy_m05_s = 50.0
[hull]
enabled = {}
subgrid_refinement = {}
[contact]
solver = "{}"
[motion]
z_m = 0.325
[time]
dt_s = 0.05
end_time_s = 50.0
)", layers, pressure, hull ? "true" : "false", subgrid, solver);
  FlowCase fc(testing::CaseFromToml(toml));
  HullSamples samples;
  FlowState s = fc.InitialState(&samples);
  double max_q = 0.0;
  EXPECT_TRUE(testing::Advance(fc, &s, 1000, [&](const FlowState& st, const StepDiagnostics&) {
    if (st.q_m2_s2.size()) max_q = std::max(max_q, st.q_m2_s2.cwiseAbs().maxCoeff());
  }));
  if (pressure == "nonhydrostatic") {
    EXPECT_LT(max_q, 1e-10) << "hydrodynamic pressure at rest, m^2/s^2";
    EXPECT_LT(s.w_m_s.cwiseAbs().maxCoeff(), 1e-10) << "vertical velocity at rest, m/s";
  }
  return s.u_m_s.cwiseAbs().maxCoeff();
}

TEST(LakeAtRest, StaysAtRestWithoutHull) {
  EXPECT_LT(MaxSpeedAfter1000Steps(false, 1, "active_set", 4), 1e-10);
}

TEST(LakeAtRest, StaysAtRestUnderAHullAtEquilibrium) {
  EXPECT_LT(MaxSpeedAfter1000Steps(true, 1, "active_set", 4), 1e-10);
  EXPECT_LT(MaxSpeedAfter1000Steps(true, 1, "uzawa", 1), 1e-10);
}

TEST(LakeAtRest, StaysAtRestWithLayersCutByTheHull) {
  // 12 layers of 0.25 m: the 0.275 m draft empties the top layer under the
  // keel, so edges there have fewer wet layers.
  EXPECT_LT(MaxSpeedAfter1000Steps(true, 12, "active_set", 4), 1e-10);
}

TEST(LakeAtRest, StaysAtRestWithTheNonHydrostaticCorrection) {
  // Two layers of 1.5 m under the 0.275 m draft; q stays zero, also under
  // the hull, and w too.
  EXPECT_LT(MaxSpeedAfter1000Steps(false, 2, "active_set", 4, "nonhydrostatic"), 1e-10);
  EXPECT_LT(MaxSpeedAfter1000Steps(true, 2, "active_set", 4, "nonhydrostatic"), 1e-10);
}

}  // namespace
}  // namespace rowflow
