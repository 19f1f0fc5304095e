#include "solver/model/flow_case.h"

#include <fmt/format.h>

#include <stdexcept>

#include "solver/mesh/cell_field_sampler.h"
#include "solver/mesh/mesh_quality.h"
#include "solver/model/case_memory.h"

namespace rowflow {

namespace {
// The case's mesh, refused before it is made (built-in rectangles) or before
// the solver is built on it (Gmsh files) when the case cannot fit in memory.
std::unique_ptr<Mesh> BuildMesh(const CaseConfig& config) {
  const MeshConfig& c = config.mesh;
  if (c.source != "gmsh") CheckFlowCaseMemory(RectangleMeshTriangleCount(c.rectangle), config);
  Mesh m = c.source == "gmsh" ? ReadGmshMesh(c.gmsh) : MakeRectangleMesh(c.rectangle);
  if (c.source == "gmsh") CheckFlowCaseMemory(m.num_cells(), config);
  const MeshQualityReport q = CheckMeshQuality(m);
  if (!q.ok) throw std::invalid_argument(q.message);
  return std::make_unique<Mesh>(std::move(m));
}
}  // namespace

FlowCase::FlowCase(const CaseConfig& config)
    : config_(config), mesh_(BuildMesh(config)), motion_(config.motion) {
  if (config.hull.enabled) {
    hull_shape_ = MakeHullShape(config.hull);
    const double keel = std::min(config.motion.z_m, config.motion.z_start_m) -
                        config.motion.heave_amplitude_m - hull_shape_->max_depth_m();
    if (keel <= -config.flow.depth_m + config.flow.min_depth_m)
      throw std::invalid_argument(fmt::format(
          "motion.z_m = {} m puts the keel at {:.4g} m, at or below the bottom (flow.depth_m = {})",
          config.motion.z_m, keel, config.flow.depth_m));
  }
  step_ = std::make_unique<HydrostaticStep>(*mesh_, config.flow, config.contact);
}

HullPose FlowCase::PoseInFrame(double t) const {
  HullPose p = motion_.PoseAt(t);
  if (boat_fixed()) p.x_m = config_.motion.x0_m;
  return p;
}

Eigen::Vector2d FlowCase::FrameVelocity(double t) const {
  return boat_fixed() ? Eigen::Vector2d(motion_.SurgeSpeedAt(t), 0.0) : Eigen::Vector2d::Zero();
}

void FlowCase::SampleHullAt(double t, HullSamples* samples) const {
  if (!hull_shape_) {
    *samples = HullSamples();
    samples->slot_of_cell.assign(mesh_->num_cells(), -1);
    return;
  }
  SampleHull(*mesh_, *hull_shape_, PoseInFrame(t), config_.hull.subgrid_refinement, samples);
}

FlowState FlowCase::InitialState(HullSamples* samples) const {
  SampleHullAt(0.0, samples);
  return step_->MakeRestState(config_.initial_level_m, has_hull() ? samples : nullptr,
                              FrameVelocity(0.0));
}

void FlowCase::PredictHead(const FlowState& state, const HullSamples& samples, double t_old,
                           double t_new, Eigen::VectorXd* guess) const {
  *guess = state.head_m;
  const double shift = PoseInFrame(t_new).x_m - PoseInFrame(t_old).x_m;
  if (shift == 0.0 || samples.cells.empty()) return;
  const CellFieldSampler sampler(*mesh_, step_->locator());
  const Eigen::VectorXd nodal = sampler.NodalValues(state.head_m);
  int hint = -1;
  for (int i : samples.cells) {
    const Eigen::Vector2d from = mesh_->cell_centroid(i) - Eigen::Vector2d(shift, 0.0);
    if (const auto h = sampler.Sample(nodal, from, &hint)) (*guess)[i] = *h;
  }
}

HullLoads FlowCase::Loads(const HullSamples& samples, const FlowState& state, double t) const {
  const HullPose p = PoseInFrame(t);
  return ComputeHullLoads(samples, step_->cell_area_m2(), HullPressureHead(state, config_.flow.gravity_m_s2), config_.flow.gravity_m_s2,
                          config_.flow.density_kg_m3, {p.x_m, p.z_m},
                          config_.hull.waterline_depth_scale_m);
}

}  // namespace rowflow
