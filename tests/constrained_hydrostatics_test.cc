// Verification 4: a hull lowered into a closed basin and held at its draft
// settles to hydrostatic equilibrium: the head is uniform (the hull pressure
// is lambda = g x the depth below the surrounding level, which has risen by
// the displaced volume over the basin area), and the vertical force equals
// rho g x the exact displaced volume of the semi-ellipsoid cap.
// Mesh: the paper's 15 m basin, spacing 0.25 m (about 8,300 triangles),
// 4 x 4 subgrid samples of Psi per cell. theta = 1 with dt = 0.1 s damps the
// sloshing left by the lowering within the 60 s simulated.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "solver/hull/semi_ellipsoid_hull.h"
#include "tests/test_support.h"

namespace rowflow {
namespace {

struct Equilibrium {
  double level_m, head_spread_m, force_z_N, exact_force_z_N, level_from_volume_m, max_speed_m_s;
};

Equilibrium LowerAndSettle(int subgrid) {
  const std::string toml = fmt::format(R"(
[mesh]
spacing_m = 0.25
[flow]
depth_m = 3.0
theta = 1.0
chezy_m05_s = 15.0
[hull]
subgrid_refinement = {}
[motion]
z_start_m = 0.6
z_m = 0.325
sink_time_s = 2.0
[time]
dt_s = 0.1
end_time_s = 60.0
)", subgrid);
  FlowCase fc(testing::CaseFromToml(toml));
  HullSamples samples;
  FlowState s = fc.InitialState(&samples);
  EXPECT_TRUE(testing::Advance(fc, &s, 600));
  fc.SampleHullAt(s.time_s, &samples);
  Equilibrium e{};
  // Surrounding level: mean eta over cells without hull samples.
  double a = 0, v = 0;
  for (int i = 0; i < fc.mesh().num_cells(); ++i)
    if (samples.slot_of_cell[i] < 0) {
      a += fc.mesh().cell_area_m2(i);
      v += fc.mesh().cell_area_m2(i) * s.eta_m[i];
    }
  e.level_m = v / a;
  e.head_spread_m = s.head_m.maxCoeff() - s.head_m.minCoeff();
  const HullLoads loads = fc.Loads(samples, s, s.time_s);
  e.force_z_N = loads.force_N.z();
  const SemiEllipsoidHull hull;
  const double displaced_m3 = hull.DisplacedVolume_m3(0.325 - e.level_m);
  e.exact_force_z_N = 1000.0 * 9.81 * displaced_m3;
  e.level_from_volume_m = displaced_m3 / fc.mesh().total_area_m2();
  e.max_speed_m_s = s.u_m_s.cwiseAbs().maxCoeff();
  return e;
}

TEST(ConstrainedHydrostatics, ForceEqualsWeightOfDisplacedWaterWithinHalfAPercent) {
  const Equilibrium e = LowerAndSettle(4);
  fmt::print("level {:.6f} m (from volume {:.6f} m), head spread {:.3g} m, force {:.2f} N, "
             "exact {:.2f} N, relative error {:.3e}\n",
             e.level_m, e.level_from_volume_m, e.head_spread_m, e.force_z_N, e.exact_force_z_N,
             e.force_z_N / e.exact_force_z_N - 1);
  EXPECT_LT(e.max_speed_m_s, 1e-4);  // settled
  // The level rose by the displaced volume over the basin area (1.79 mm).
  EXPECT_NEAR(e.level_m, e.level_from_volume_m, 0.02 * e.level_from_volume_m);
  // Uniform head: lambda = g (level - Psi) under the hull.
  EXPECT_LT(e.head_spread_m, 1e-5);
  EXPECT_NEAR(e.force_z_N, e.exact_force_z_N, 0.005 * e.exact_force_z_N)
      << "force " << e.force_z_N << " N, exact " << e.exact_force_z_N << " N";
}

}  // namespace
}  // namespace rowflow
