// Issue 3, invariant 5 (energy): over whole strokes the rowers' muscle work
// equals the blades' slip losses + viscous and air drag + the work the hull
// does on the water + the change of mechanical energy of boat and crew, up
// to the body scheme's own error, which must fall as O(dt^2). Surge-only
// (both oar models) and coupled to the flow on a CI-size mesh.
#include <gtest/gtest.h>

#include <cmath>

#include "solver/model/forward_model.h"
#include "tests/test_support.h"

namespace rowflow {
namespace {

struct Balance {
  double rowers_J = 0, remainder_J = 0;
};

Balance Run(const std::string& toml, int steps_per_stroke) {
  const std::string run = "[run]\nsteps_per_stroke = " + std::to_string(steps_per_stroke) +
                          "\nfixed_strokes = 4\naverage_strokes = 2\n";
  const ForwardModel fm(ParseCaseConfig(toml + run, "energy.toml"));
  const ForwardEvaluation e = fm.Evaluate(fm.defaults());
  EXPECT_TRUE(e.ok) << e.message;
  if (!e.ok) return {};
  const auto& o = e.outputs;
  // The outputs add up as documented (scull_run.h).
  EXPECT_NEAR(o.at("energy_rowers_J"),
              o.at("energy_oar_loss_J") + o.at("energy_viscous_J") + o.at("energy_air_J") +
                  o.at("energy_to_water_J") + o.at("delta_energy_boat_crew_J") +
                  o.at("energy_balance_remainder_J"),
              1e-9 * o.at("energy_rowers_J"));
  // The muscles do at least the handle work, and every sink is a loss.
  EXPECT_GT(o.at("energy_rowers_J"), o.at("energy_handle_J"));
  EXPECT_GT(o.at("energy_oar_loss_J"), 0);
  EXPECT_GT(o.at("energy_viscous_J"), 0);
  return {o.at("energy_rowers_J"), o.at("energy_balance_remainder_J")};
}

// Remainders at dt, dt/2, dt/4: relative size and observed order.
void ExpectSecondOrder(const std::string& toml, int steps, double max_relative) {
  const Balance a = Run(toml, steps), b = Run(toml, 2 * steps), c = Run(toml, 4 * steps);
  const double p1 = std::log2(std::abs(a.remainder_J / b.remainder_J));
  const double p2 = std::log2(std::abs(b.remainder_J / c.remainder_J));
  ::testing::Test::RecordProperty("remainders_J", ::testing::PrintToString(std::vector<double>{
                                     a.remainder_J, b.remainder_J, c.remainder_J}));
  EXPECT_LT(std::abs(a.remainder_J), max_relative * a.rowers_J);
  EXPECT_GT(p1, 1.8) << a.remainder_J << " " << b.remainder_J;
  EXPECT_GT(p2, 1.8) << b.remainder_J << " " << c.remainder_J;
}

TEST(ScullEnergyBalance, SurgeOnlyPrescribedForcesCloseAtSecondOrder) {
  // Measured: 0.53, 0.14, 0.037 J of 7.6 kJ (60, 120, 240 steps per stroke).
  ExpectSecondOrder(testing::QuadCrewTables("surge_only", 5.8), 60, 1e-4);
}

TEST(ScullEnergyBalance, SurgeOnlyBladeModelClosesAtSecondOrder) {
  std::string toml = testing::QuadCrewTables("surge_only", 5.8);
  toml.replace(toml.find("target_power_W = 500.0"), 22, "model = \"blade\"");
  ExpectSecondOrder(toml, 60, 1e-4);
}

TEST(ScullEnergyBalance, CoupledToTheFlowClosesAtSecondOrder) {
  // 2.4k triangles, 5 m deep, boat-fixed frame. Measured: -2.2, -0.54,
  // -0.095 J of 7.5 kJ (60, 120, 240 steps per stroke). The water side (the
  // energy_to_water_J split into radiation, change of the water's energy
  // and the flow scheme's dissipation) is not measured here.
  const std::string toml =
      testing::QuadCrewTables("flow", 5.8, "subgrid_refinement = 2") + testing::QuadCiMeshTables();
  ExpectSecondOrder(toml, 60, 1e-3);
}

}  // namespace
}  // namespace rowflow
