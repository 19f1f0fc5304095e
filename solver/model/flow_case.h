// A flow case assembled from its configuration: mesh (checked), hull shape,
// prescribed motion, frame and the hydrostatic step. It owns these parts and
// answers what the time loop needs at each step; it holds no time-loop
// state itself (the loop owns the FlowState).
#pragma once

#include <memory>

#include "solver/contact/hull_samples.h"
#include "solver/flow/hydrostatic_step.h"
#include "solver/hull/hull_forces.h"
#include "solver/mesh/mesh.h"
#include "solver/model/case_config.h"

namespace rowflow {

class FlowCase {
 public:
  // Builds and checks everything; throws std::invalid_argument on a mesh the
  // scheme cannot handle (naming the triangle) or a hull touching the bottom.
  explicit FlowCase(const CaseConfig& config);

  const CaseConfig& config() const { return config_; }
  const Mesh& mesh() const { return *mesh_; }
  HydrostaticStep& step() { return *step_; }
  const HydrostaticStep& step() const { return *step_; }
  bool has_hull() const { return hull_shape_ != nullptr; }
  const HullShape* hull_shape() const { return hull_shape_.get(); }
  bool boat_fixed() const { return config_.frame == "boat_fixed"; }

  // Pose in the computational frame (earth frame, or the boat-fixed frame
  // whose origin moves with S_x(t) - x0) and the frame's velocity.
  HullPose PoseInFrame(double t_s) const;
  Eigen::Vector2d FrameVelocity(double t_s) const;
  void SampleHullAt(double t_s, HullSamples* samples) const;
  // Still water at the configured level, with the hull at its t = 0 pose.
  FlowState InitialState(HullSamples* samples_at_zero) const;
  // Starting point for the constraint solve of the step t_old -> t_new: H^n
  // carried along with the hull's displacement (P1 interpolation) in the
  // cells the hull covers at t_new, H^n elsewhere. In the boat-fixed frame
  // the hull does not move across the mesh and this is H^n.
  void PredictHead(const FlowState& state, const HullSamples& samples_new, double t_old,
                   double t_new, Eigen::VectorXd* head_guess) const;
  // Force and moment on the hull (about its reference point) for a state.
  HullLoads Loads(const HullSamples& samples, const FlowState& state, double t_s) const;

 private:
  CaseConfig config_;
  std::unique_ptr<Mesh> mesh_;
  std::unique_ptr<HullShape> hull_shape_;
  PrescribedMotion motion_;
  std::unique_ptr<HydrostaticStep> step_;
};

}  // namespace rowflow
