// Horizontal eddy viscosity: the lowest vortex mode of a closed square basin
// with free-slip walls, stream function psi = sin(pi x / L) sin(pi y / L),
// decays as exp(-2 nu (pi / L)^2 t). The initial edge fluxes are differences
// of psi at the edge's nodes, so the field is discretely divergence-free
// and raises no elevation. Measured: the projection of the reconstructed
// velocity on the mode, after 5 s. The inviscid run also measures the
// damping of the semi-Lagrangian interpolation (h = 0.05 m, dt = 0.01 s).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_support.h"

namespace rowflow {
namespace {

double VortexDecay(double nu_m2_s, double* eta_max_m) {
  const double length_m = 2.0, a = 0.01;
  const std::string toml = fmt::format(R"(
[mesh]
x_min_m = 0.0
x_max_m = {0}
y_min_m = 0.0
y_max_m = {0}
spacing_m = 0.05
[flow]
depth_m = 1.0
theta = 0.55
horizontal_viscosity_m2_s = {1}
[hull]
enabled = false
[time]
dt_s = 0.01
end_time_s = 1.0
)", length_m, nu_m2_s);
  FlowCase fc(testing::CaseFromToml(toml));
  HullSamples none;
  FlowState s = fc.InitialState(&none);
  const Mesh& m = fc.mesh();
  const double k = M_PI / length_m;
  auto psi = [&](const Eigen::Vector2d& p) { return a * std::sin(k * p.x()) * std::sin(k * p.y()); };
  auto mode = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(a * k * std::sin(k * p.x()) * std::cos(k * p.y()),
                           -a * k * std::cos(k * p.x()) * std::sin(k * p.y()));
  };
  for (int j = 0; j < m.num_edges(); ++j) {
    const Eigen::Vector2d p = m.node(m.edge_nodes(j)[0]), q = m.node(m.edge_nodes(j)[1]);
    const Eigen::Vector2d t = q - p, n0(t.y() / t.norm(), -t.x() / t.norm());
    const double flux = (psi(q) - psi(p)) / m.edge_length_m(j);  // along n0
    s.u_m_s(0, j) = n0.dot(m.edge_normal(j)) > 0 ? flux : -flux;
  }
  auto amplitude = [&](const FlowState& st) {
    const auto v = fc.step().DepthAveragedVelocity(st);
    double num = 0, den = 0;
    for (int i = 0; i < m.num_cells(); ++i) {
      const Eigen::Vector2d w = mode(m.cell_centroid(i)) * m.cell_area_m2(i);
      num += w.dot(v[i]);
      den += w.dot(mode(m.cell_centroid(i)));
    }
    return num / den;
  };
  const double a0 = amplitude(s);
  EXPECT_TRUE(testing::Advance(fc, &s, 500));
  *eta_max_m = s.eta_m.cwiseAbs().maxCoeff();
  return amplitude(s) / a0;
}

TEST(HorizontalViscosity, VortexModeDecaysAtTheViscousRate) {
  // The semi-Lagrangian interpolation damps the mode too (by about h^2 / dt
  // per unit time); both act on the same mode, so the ratio of the decays
  // with and without viscosity isolates the viscous operator.
  const double nu = 0.01, k = M_PI / 2.0, expected = std::exp(-2 * nu * k * k * 5.0);  // 0.7813
  double eta_viscous = 0, eta_inviscid = 0;
  const double viscous = VortexDecay(nu, &eta_viscous);
  const double inviscid = VortexDecay(0.0, &eta_inviscid);
  fmt::print("vortex decay over 5 s: with nu {:.4f}, without {:.4f}, ratio {:.4f}, exact viscous "
             "factor {:.4f}; max |eta| {:.2e} m\n",
             viscous, inviscid, viscous / inviscid, expected, eta_viscous);
  EXPECT_NEAR(viscous / inviscid, expected, 0.01);
  EXPECT_LT(eta_viscous, 1e-4);
}

}  // namespace
}  // namespace rowflow
