#include "adjoint/crew_drive_linearization.h"

#include <stdexcept>

namespace rowflow::adjoint {

namespace {

// A rower's block of z (CrewDriveLinearization's layout) to and from its
// state, in any scalar.
template <typename T>
void RowerToValues(const RowerDriveStateT<T>& r, T* v) {
  const OarLoadsT<T>& l = r.half_old;
  const T values[CrewDriveLinearization::kRowerValues] = {
      r.theta_rad, r.catch_time_s, r.finish_time_s, r.finish_hands_speed_m_s,
      r.finish_extension[0], r.finish_extension[1], r.finish_extension[2], l.handle_force_N,
      l.handle_power_W, l.blade_loss_W, l.propulsive_force_N, l.hands_force_x_N,
      l.blade_slip_m_s, l.drive_fraction, r.force_scale_N, r.stroke_work_J, r.stroke_time_s};
  for (int k = 0; k < CrewDriveLinearization::kRowerValues; ++k) v[k] = values[k];
}

template <typename T>
void ValuesToRower(const T* v, RowerDriveStateT<T>* r) {
  OarLoadsT<T>& l = r->half_old;
  T* fields[CrewDriveLinearization::kRowerValues] = {
      &r->theta_rad, &r->catch_time_s, &r->finish_time_s, &r->finish_hands_speed_m_s,
      &r->finish_extension[0], &r->finish_extension[1], &r->finish_extension[2],
      &l.handle_force_N, &l.handle_power_W, &l.blade_loss_W, &l.propulsive_force_N,
      &l.hands_force_x_N, &l.blade_slip_m_s, &l.drive_fraction, &r->force_scale_N,
      &r->stroke_work_J, &r->stroke_time_s};
  for (int k = 0; k < CrewDriveLinearization::kRowerValues; ++k) *fields[k] = v[k];
}

// One rower's step and the scull step's bookkeeping (CrewDrive::Settle) in
// scalar J from its block of z^n (carrying J's seeds): its block of z^{n+1}
// and its segments at t^{n+1}.
template <typename J>
void StepRower(const CrewDriveT<J>& drive, int i, bool in_drive, const J* values, const J& t_n,
               const J& dt, const J& u, const J& target, J* out,
               std::vector<PointMassT<J>>* masses) {
  RowerDriveStateT<J> r;
  r.in_drive = in_drive;
  ValuesToRower(values, &r);
  RowerDriveStateT<J> after;
  OarLoadsT<J> loads;
  drive.AdvanceRower(i, r, t_n, dt, u, &after, &loads, masses);
  drive.Settle(r, loads, t_n, dt, target, &after);
  RowerToValues(after, out);
}

}  // namespace

struct CrewDriveLinearization::JetCrew {
  explicit JetCrew(const Crew& crew) : crew(crew.options().Cast<Jet>()), drive(this->crew) {}
  CrewT<Jet> crew;
  CrewDriveT<Jet> drive;
};

CrewDriveLinearization::CrewDriveLinearization(const ScullModel& model) {
  if (!model.crew_drive())
    throw std::invalid_argument(
        "CrewDriveLinearization needs oars.model = \"dynamic\" and at least one rower");
  jet_ = std::make_unique<JetCrew>(model.crew());
  target_power_W_ = model.scull().crew.oars.target_power_W;
  rowers_ = model.crew().num_rowers();
  size_ = rowers_ * kRowerValues + 4 * num_segments();
}

CrewDriveLinearization::~CrewDriveLinearization() = default;

Eigen::VectorXd CrewDriveLinearization::Values(const CrewDriveState& s) const {
  Eigen::VectorXd z(size_);
  for (int i = 0; i < rowers_; ++i) RowerToValues(s.rowers[i], z.data() + i * kRowerValues);
  for (int k = 0; k < num_segments(); ++k) {
    z.segment<2>(masses_old_offset() + 2 * k) = s.masses_old[k].position_m;
    z.segment<2>(masses_offset() + 2 * k) = s.masses[k].position_m;
  }
  return z;
}

CrewDriveState CrewDriveLinearization::WithValues(const CrewDriveState& s,
                                                  const Eigen::VectorXd& z) const {
  CrewDriveState out = s;
  for (int i = 0; i < rowers_; ++i) ValuesToRower(z.data() + i * kRowerValues, &out.rowers[i]);
  for (int k = 0; k < num_segments(); ++k) {
    out.masses_old[k].position_m = z.segment<2>(masses_old_offset() + 2 * k);
    out.masses[k].position_m = z.segment<2>(masses_offset() + 2 * k);
  }
  return out;
}

void CrewDriveLinearization::Linearize(const CrewDriveState& before, double t_n, double dt,
                                       double u) {
  a_.setZero(size_, size_);
  b_.setZero(size_);
  c_.setZero(size_);
  // The levels shift: the segments at t^n become those at t^{n-1}.
  for (int k = 0; k < 2 * num_segments(); ++k) a_(masses_old_offset() + k, masses_offset() + k) = 1;
  const int speed = kRowerValues, power = kRowerValues + 1;  // the Jet's directions of U, ln P
  Jet target(target_power_W_);
  target.v[power] = target_power_W_;
  for (int i = 0; i < rowers_; ++i) {
    double values[kRowerValues];
    RowerToValues(before.rowers[i], values);
    Jet seeded[kRowerValues], out[kRowerValues];
    for (int k = 0; k < kRowerValues; ++k) seeded[k] = Jet(values[k], k);
    std::vector<PointMassT<Jet>> masses;
    StepRower(jet_->drive, i, before.rowers[i].in_drive, seeded, Jet(t_n), Jet(dt), Jet(u, speed),
              target, out, &masses);
    const int row = i * kRowerValues;
    for (int k = 0; k < kRowerValues; ++k) {
      a_.block(row + k, row, 1, kRowerValues) = out[k].v.head<kRowerValues>().transpose();
      b_[row + k] = out[k].v[speed];
      c_[row + k] = out[k].v[power];
    }
    for (int s = 0; s < kNumSegments; ++s)
      for (int c = 0; c < 2; ++c) {
        const Jet& x = masses[s].position_m[c];
        const int at = masses_offset() + 2 * (i * kNumSegments + s) + c;
        a_.block(at, row, 1, kRowerValues) = x.v.head<kRowerValues>().transpose();
        b_[at] = x.v[speed];
      }
  }
}

namespace {

// Adds chunk c's derivatives of x into row `row` of *jac.
void AddRow(const CrewLinearization& crew, int c, const CrewJet& x, int row,
            Eigen::MatrixXd* jac) {
  const std::vector<int>& p = crew.chunk(c);
  for (size_t k = 0; k < p.size(); ++k) (*jac)(row, p[k]) += x.v[k];
}

}  // namespace

void CrewDriveLinearization::LinearizeParameters(const CrewLinearization& crew,
                                                 const CrewDriveState& before, double t_n,
                                                 double dt, double u) {
  p_.setZero(size_, crew.num_parameters());
  for (int c = 0; c < crew.num_chunks(); ++c) {
    const CrewDriveT<CrewJet>& drive = crew.drive(c);
    for (int i = 0; i < rowers_; ++i) {
      double values[kRowerValues];
      RowerToValues(before.rowers[i], values);
      CrewJet fixed[kRowerValues], out[kRowerValues];
      for (int k = 0; k < kRowerValues; ++k) fixed[k] = CrewJet(values[k]);
      std::vector<PointMassT<CrewJet>> masses;
      StepRower(drive, i, before.rowers[i].in_drive, fixed, CrewJet(t_n), CrewJet(dt), CrewJet(u),
                CrewJet(target_power_W_), out, &masses);
      for (int k = 0; k < kRowerValues; ++k) AddRow(crew, c, out[k], i * kRowerValues + k, &p_);
      for (int s = 0; s < kNumSegments; ++s)
        for (int xy = 0; xy < 2; ++xy)
          AddRow(crew, c, masses[s].position_m[xy],
                 masses_offset() + 2 * (i * kNumSegments + s) + xy, &p_);
    }
  }
}

Eigen::MatrixXd CrewDriveLinearization::InitialParameterJacobian(const CrewLinearization& crew,
                                                                 double dt) const {
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(size_, crew.num_parameters());
  for (int c = 0; c < crew.num_chunks(); ++c) {
    const CrewDriveStateT<CrewJet> st = crew.drive(c).Initial(dt);
    for (int i = 0; i < rowers_; ++i) {
      CrewJet out[kRowerValues];
      RowerToValues(st.rowers[i], out);
      for (int k = 0; k < kRowerValues; ++k) AddRow(crew, c, out[k], i * kRowerValues + k, &jac);
    }
    for (int k = 0; k < num_segments(); ++k)
      for (int xy = 0; xy < 2; ++xy) {
        AddRow(crew, c, st.masses_old[k].position_m[xy], masses_old_offset() + 2 * k + xy, &jac);
        AddRow(crew, c, st.masses[k].position_m[xy], masses_offset() + 2 * k + xy, &jac);
      }
  }
  return jac;
}

}  // namespace rowflow::adjoint
