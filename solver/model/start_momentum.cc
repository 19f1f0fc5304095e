#include "solver/model/start_momentum.h"

#include "solver/model/scull_model.h"

namespace rowflow {

namespace {

void MassesAtLevels(const ScullModel& model, const ScullState& s, std::vector<PointMass>* old_masses,
                    std::vector<PointMass>* masses) {
  std::vector<PointMass> crew_old, crew;
  model.CrewMassesOf(s, &crew_old, &crew);
  model.body().Gather(crew_old, old_masses);
  model.body().Gather(crew, masses);
}

}  // namespace

double CentreOfMassSurgeVelocity(const ScullModel& model, const ScullState& s) {
  std::vector<PointMass> old_masses, masses;
  MassesAtLevels(model, s, &old_masses, &masses);
  return CentreOfMassSurgeVelocity<double, double>(old_masses, masses, s.q_old, s.q, s.dt_s);
}

ScullState WithCentreOfMassSurgeVelocity(const ScullModel& model, const ScullState& s,
                                         double velocity_m_s) {
  std::vector<PointMass> old_masses, masses;
  MassesAtLevels(model, s, &old_masses, &masses);
  if (CentreOfMassSurgeVelocity<double, double>(old_masses, masses, s.q_old, s.q, s.dt_s) == velocity_m_s)
    return s;
  ScullState r = s;
  r.q_old[0] = SurgeOldForVelocity<double, double>(old_masses, masses, s.q_old, s.q, s.dt_s, velocity_m_s);
  return r;
}

}  // namespace rowflow
