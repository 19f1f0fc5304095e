// The crew's derivatives (adjoint/crew_linearization.h) against
// Richardson-extrapolated central differences of the forward model's own
// crew and equilibrium (ScullModel built at the moved registry value), for
// every crew parameter of the quad: the segments' positions, the oars'
// wrench and powers at several instants, and the equilibrium's constants.
#include "adjoint/crew_linearization.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "solver/model/parameter_registry.h"
#include "tests/test_support.h"

namespace rowflow::adjoint {
namespace {

// What the test compares, as one vector: at each instant the oars' force
// and moment, each rower's power and propulsive force and every segment's
// (x, z); then the constants.
Eigen::VectorXd Observed(const ScullModel& model, const std::vector<double>& times) {
  std::vector<double> v;
  for (double t : times) {
    const CrewState st = model.crew().StateAt(t);
    v.push_back(st.oar_wrench_body.force_N.x());
    v.push_back(st.oar_wrench_body.moment_Nm);
    for (const RowerOarState& o : st.oars) {
      v.push_back(o.power_W);
      v.push_back(o.propulsive_force_N);
    }
    std::vector<PointMass> all;
    model.body().Gather(st.masses, &all);
    for (const PointMass& p : all) {
      v.push_back(p.mass_kg);
      v.push_back(p.position_m.x());
      v.push_back(p.position_m.y());
    }
  }
  const HydrostaticEquilibrium& eq = model.equilibrium();
  for (double c : {model.friction_length_m(), eq.deck_height_m, eq.pitch_rad,
                   eq.state.heave_force_N, eq.state.pitch_moment_Nm,
                   model.surge_only_stiffness()(0, 0), model.surge_only_stiffness()(1, 1),
                   model.heave_damping_N_s_m(), model.pitch_damping_N_m_s(),
                   eq.state.wetted_area_m2})
    v.push_back(c);
  return Eigen::Map<Eigen::VectorXd>(v.data(), v.size());
}

Eigen::VectorXd Linearized(const CrewLinearization& crew, int c, int k,
                           const std::vector<double>& times) {
  std::vector<double> v;
  for (double t : times) {
    const CrewStateT<CrewJet> st = crew.StateAt(c, t);
    v.push_back(st.oar_wrench_body.force_N.x().v[k]);
    v.push_back(st.oar_wrench_body.moment_Nm.v[k]);
    for (const auto& o : st.oars) {
      v.push_back(o.power_W.v[k]);
      v.push_back(o.propulsive_force_N.v[k]);
    }
    for (const auto& p : crew.GatheredMassesAt(c, t)) {
      v.push_back(p.mass_kg.v[k]);
      v.push_back(p.position_m.x().v[k]);
      v.push_back(p.position_m.y().v[k]);
    }
  }
  const EquilibriumConstantsT<CrewJet>& q = crew.constants(c);
  for (const CrewJet& x : {q.friction_length_m, q.deck_height_m, q.pitch_rad, q.heave_force_N,
                           q.pitch_moment_Nm, q.stiffness(0, 0), q.stiffness(1, 1),
                           q.heave_damping_N_s_m, q.pitch_damping_N_m_s, q.wetted_area_m2})
    v.push_back(x.v[k]);
  return Eigen::Map<Eigen::VectorXd>(v.data(), v.size());
}

TEST(CrewLinearization, MatchesDifferencesOfTheForwardModelsCrew) {
  CaseConfig config = testing::CaseFromToml(testing::QuadCrewTables("surge_only", 5.8) + R"(
[run]
steps_per_stroke = 60
)");
  config.scull->ballast.front().mass_kg = 10.0;
  config.scull->ballast.front().position_m.x() = 1.0;
  const ScullModel model(config);
  const CrewLinearization crew(model);
  const ParameterRegistry registry(config);
  const double period = model.crew().period_s();
  // Catch, drive (legs, trunk, arms), finish, recovery.
  const std::vector<double> times = {0.03 * period,  0.11 * period, 0.2 * period, 0.33 * period,
                                     0.44 * period, 0.6 * period,  0.85 * period};
  ASSERT_EQ(crew.num_parameters(), 27);
  for (int c = 0; c < crew.num_chunks(); ++c)
    for (size_t k = 0; k < crew.chunk(c).size(); ++k) {
      const std::string& name = crew.names()[crew.chunk(c)[k]];
      const ParameterInfo& info = registry[registry.IndexOf(name)];
      const double value = info.get(config), h = 1e-4 * (info.upper - info.lower);
      auto at = [&](double e) {
        return Observed(ScullModel(registry.Apply(config, {{name, value + e}})), times);
      };
      auto quotient = [&](double e) { return Eigen::VectorXd((at(e) - at(-e)) / (2 * e)); };
      const Eigen::VectorXd fd = (4 * quotient(h / 2) - quotient(h)) / 3;
      const Eigen::VectorXd jet = Linearized(crew, c, static_cast<int>(k), times);
      ASSERT_EQ(fd.size(), jet.size());
      // The error in the change over the parameter's range R, relative to
      // the entry's size: |fd - jet| R / (|f| + R |fd|).
      const Eigen::VectorXd f = Observed(model, times);
      const double range = info.upper - info.lower;
      double worst = 0;
      int worst_i = 0;
      for (Eigen::Index i = 0; i < fd.size(); ++i) {
        const double e = std::abs(fd[i] - jet[i]) * range /
                         std::max(std::abs(f[i]) + range * std::abs(fd[i]), 1e-12);
        if (e > worst) {
          worst = e;
          worst_i = static_cast<int>(i);
        }
      }
      fmt::print("{:<30} largest error {:.2e} (entry {}: jet {:.9g}, fd {:.9g})\n", name, worst,
                 worst_i, jet[worst_i], fd[worst_i]);
      // Worst measured: 2.1e-6 (the trunk's finish angle, a hands sample at
      // 0.44 of the period, where the differences' truncation at the
      // windows' C2 joints is of that size).
      EXPECT_LT(worst, 5e-6) << name;
    }
}

}  // namespace
}  // namespace rowflow::adjoint
