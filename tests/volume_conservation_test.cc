// Verification 2: the change of the total water volume equals the volume
// that crossed the open boundaries, to 1e-12 relative, with the hull
// constraint active (a hull that surges, heaves and pitches), hydrostatic
// and with the non-hydrostatic correction.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_support.h"

namespace rowflow {
namespace {

struct Bookkeeping {
  double relative_error = 0, outflow_m3 = 0, max_linear_solves = 0;
};

Bookkeeping RunMovingHull(const std::string& frame, const std::string& boundary, const std::string& solver,
                int subgrid, int layers, const std::string& pressure = "hydrostatic") {
  const std::string toml = fmt::format(R"(
frame = "{0}"
[mesh]
x_min_m = -8.0
x_max_m = 8.0
y_min_m = -4.0
y_max_m = 4.0
spacing_m = 0.3
west = "{1}"
east = "{1}"
south = "{1}"
north = "{1}"
[flow]
depth_m = 2.0
num_layers = {4}
pressure = "{5}"
sponge_width_m = 1.0
[hull]
subgrid_refinement = {3}
[contact]
solver = "{2}"
uzawa_epsilon = 1e-6
[motion]
x0_m = -1.0
z_m = 0.35
speed_m_s = 1.5
ramp_time_s = 0.5
heave_amplitude_m = 0.04
heave_period_s = 0.8
pitch_amplitude_deg = 1.0
pitch_period_s = 1.1
[time]
dt_s = 0.02
end_time_s = 3.0
)", frame, boundary, solver, subgrid, layers, pressure);
  FlowCase fc(testing::CaseFromToml(toml));
  FlowRunSummary sum = RunFlowCase(fc, {});
  EXPECT_EQ(sum.termination, FlowRunSummary::Termination::kCompleted) << sum.message;
  return {sum.volume_error_relative, sum.boundary_outflow_m3,
          static_cast<double>(sum.max_linear_solves)};
}

TEST(VolumeConservation, ClosedBasinMovingHullActiveSet) {
  const Bookkeeping b = RunMovingHull("inertial", "wall", "active_set", 4, 1);
  EXPECT_EQ(b.outflow_m3, 0.0);
  EXPECT_LT(b.relative_error, 1e-12);
}

TEST(VolumeConservation, OpenBoundariesBoatFixedFrameActiveSet) {
  const Bookkeeping b = RunMovingHull("boat_fixed", "open", "active_set", 4, 1);
  EXPECT_GT(std::abs(b.outflow_m3), 1e-6);  // volume does cross the boundary
  EXPECT_LT(b.relative_error, 1e-12);
}

TEST(VolumeConservation, OpenBoundariesUzawaWithLayers) {
  // Uzawa is stopped early (epsilon 1e-6): conservation does not depend on
  // its tolerance, since the fluxes use the head the solve saw.
  const Bookkeeping b = RunMovingHull("inertial", "open", "uzawa", 1, 4);
  EXPECT_LT(b.relative_error, 1e-12);
}

TEST(VolumeConservation, NonHydrostaticCorrectionClosedAndOpen) {
  // The correction moves eta by its fluxes' divergence: conservation holds
  // with it, in the closed basin and through open boundaries in the
  // boat-fixed frame.
  const Bookkeeping closed = RunMovingHull("inertial", "wall", "active_set", 4, 2, "nonhydrostatic");
  EXPECT_EQ(closed.outflow_m3, 0.0);
  EXPECT_LT(closed.relative_error, 1e-12);
  const Bookkeeping open = RunMovingHull("boat_fixed", "open", "active_set", 4, 2, "nonhydrostatic");
  EXPECT_GT(std::abs(open.outflow_m3), 1e-6);
  EXPECT_LT(open.relative_error, 1e-12);
}

}  // namespace
}  // namespace rowflow
