// The dynamic oar: the balanced speed holds the handle force, the lever's
// power splits exactly into work on the boat and slip, the slip never
// gains energy, and an unloaded blade moves with the water.
#include "solver/body/oar_drive.h"

#include <gtest/gtest.h>

#include <cmath>

namespace rowflow {
namespace {

OarOptions Dynamic() {
  OarOptions o;
  o.model = "dynamic";
  return o;
}

TEST(OarDrive, BalancedSpeedHoldsTheHandleForce) {
  const OarDrive drive(Dynamic());
  for (double theta : {-1.1, -0.5, 0.0, 0.3, 0.9})
    for (double u : {0.0, 1.0, 4.7, 6.5})
      for (double force : {1.0, 50.0, 300.0, 900.0}) {
        if (u == 0.0 && theta == 0.0 && force < 10) continue;
        const double omega = drive.BalancedSpeed(theta, u, force);
        const OarLoads l = drive.Loads(theta, omega, u);
        EXPECT_NEAR(l.handle_force_N, force, 1e-10 * force) << theta << " " << u << " " << force;
        // A loaded blade turns faster than the water carries it.
        EXPECT_GT(omega, u * std::cos(theta) / drive.options().outboard_m);
      }
}

TEST(OarDrive, UnloadedBladeMovesWithTheWater) {
  const OarDrive drive(Dynamic());
  for (double theta : {-1.0, 0.0, 0.7}) {
    const double omega = drive.BalancedSpeed(theta, 4.5, 0.0);
    EXPECT_NEAR(omega, 4.5 * std::cos(theta) / drive.options().outboard_m, 1e-14);
    const OarLoads l = drive.Loads(theta, omega, 4.5);
    EXPECT_NEAR(l.handle_force_N, 0.0, 1e-9);
    EXPECT_NEAR(l.propulsive_force_N, 0.0, 1e-9);
    // A negative handle force counts as none: the blade never backs water
    // in the balance.
    EXPECT_EQ(drive.BalancedSpeed(theta, 4.5, -20.0), omega);
  }
}

TEST(OarDrive, LeverPowerIsWorkOnTheBoatPlusSlip) {
  // For any oar speed (loaded, backing water, immersed in part): 2 F_h L_i
  // omega = 2 F_x U + (-2 F . v), and the slip term is >= 0.
  const OarDrive drive(Dynamic());
  for (double theta : {-1.0, -0.3, 0.0, 0.6})
    for (double omega : {-1.0, 0.0, 0.8, 2.5, 4.0})
      for (double immersion : {0.3, 1.0}) {
        const double u = 4.2;
        const OarLoads l = drive.Loads(theta, omega, u, immersion);
        EXPECT_NEAR(l.handle_power_W, l.propulsive_force_N * u + l.blade_loss_W,
                    1e-10 * (1 + std::abs(l.handle_power_W)));
        EXPECT_GE(l.blade_loss_W, 0.0);
        EXPECT_NEAR(l.hands_force_x_N, -2 * l.handle_force_N * std::cos(theta), 1e-10);
      }
}

TEST(OarDrive, FasterBoatNeedsAFasterSweepAndWastesLess) {
  // At one handle force the slip (and its share of the power) falls as the
  // boat speeds up: the water, not the rower's timing, sets the sweep.
  const OarDrive drive(Dynamic());
  const double theta = -0.2, force = 300.0;
  double last_omega = 0, last_share = 1;
  for (double u : {3.0, 4.0, 5.0, 6.0}) {
    const double omega = drive.BalancedSpeed(theta, u, force);
    const OarLoads l = drive.Loads(theta, omega, u);
    const double share = l.blade_loss_W / l.handle_power_W;
    EXPECT_GT(omega, last_omega);
    EXPECT_LT(share, last_share);
    last_omega = omega;
    last_share = share;
  }
}

TEST(OarOptions, DynamicModelRangesAreChecked) {
  OarOptions o = Dynamic();
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.catch_time_s = 0.5;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("oars.catch_time_s = 0.5"), std::string::npos) << error;
  o = Dynamic();
  o.max_drive_fraction = 0.95;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("oars.max_drive_fraction"), std::string::npos) << error;
}

}  // namespace
}  // namespace rowflow
