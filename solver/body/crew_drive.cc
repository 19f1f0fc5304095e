#include "solver/body/crew_drive.h"

#include <fmt/format.h>

#include <stdexcept>

namespace rowflow {

namespace {
constexpr int kPackedPerRower = 18;
}  // namespace

template <>
std::vector<double> CrewDriveStateT<double>::Pack() const {
  std::vector<double> p;
  for (const RowerDriveState& r : rowers) {
    const OarLoads& l = r.half_old;
    const double v[kPackedPerRower] = {r.theta_rad, r.in_drive ? 1.0 : 0.0, r.catch_time_s,
                                       r.finish_time_s, r.finish_hands_speed_m_s,
                                       r.finish_extension[0], r.finish_extension[1],
                                       r.finish_extension[2], l.handle_force_N, l.handle_power_W,
                                       l.blade_loss_W, l.propulsive_force_N, l.hands_force_x_N,
                                       l.blade_slip_m_s, l.drive_fraction, r.force_scale_N,
                                       r.stroke_work_J, r.stroke_time_s};
    p.insert(p.end(), v, v + kPackedPerRower);
  }
  for (const auto* level : {&masses_old, &masses})
    for (const PointMass& m : *level) {
      p.push_back(m.mass_kg);
      p.push_back(m.position_m.x());
      p.push_back(m.position_m.y());
    }
  return p;
}

template <>
CrewDriveStateT<double> CrewDriveStateT<double>::Unpack(const std::vector<double>& p,
                                                        int rowers) {
  const size_t expect = static_cast<size_t>(rowers) * (kPackedPerRower + 2 * 3 * kNumSegments);
  if (p.size() != expect)
    throw std::invalid_argument(fmt::format(
        "the crew's drive state has {} values, {} rowers with dynamic oars need {}", p.size(),
        rowers, expect));
  CrewDriveState s;
  size_t k = 0;
  for (int i = 0; i < rowers; ++i, k += kPackedPerRower) {
    RowerDriveState r;
    r.theta_rad = p[k];
    r.in_drive = p[k + 1] != 0.0;
    r.catch_time_s = p[k + 2];
    r.finish_time_s = p[k + 3];
    r.finish_hands_speed_m_s = p[k + 4];
    r.finish_extension = {p[k + 5], p[k + 6], p[k + 7]};
    OarLoads& l = r.half_old;
    l.handle_force_N = p[k + 8];
    l.handle_power_W = p[k + 9];
    l.blade_loss_W = p[k + 10];
    l.propulsive_force_N = p[k + 11];
    l.hands_force_x_N = p[k + 12];
    l.blade_slip_m_s = p[k + 13];
    l.drive_fraction = p[k + 14];
    r.force_scale_N = p[k + 15];
    r.stroke_work_J = p[k + 16];
    r.stroke_time_s = p[k + 17];
    s.rowers.push_back(r);
  }
  for (auto* level : {&s.masses_old, &s.masses})
    for (int j = 0; j < rowers * kNumSegments; ++j, k += 3)
      level->push_back({p[k], Eigen::Vector2d(p[k + 1], p[k + 2])});
  return s;
}

template class CrewDriveT<double>;

}  // namespace rowflow
