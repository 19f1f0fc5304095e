// A rowflow case: everything `rowflow simulate` needs, read from TOML and
// validated as a whole before anything runs or is written.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "solver/contact/constrained_elevation_solver.h"
#include "solver/flow/flow_options.h"
#include "solver/hull/hull_shape.h"
#include "solver/mesh/gmsh_reader.h"
#include "solver/mesh/rectangle_mesh.h"
#include "solver/model/kelvin_wake.h"
#include "solver/model/prescribed_motion.h"
#include "solver/model/scull_config.h"

namespace rowflow {

struct MeshConfig {
  std::string source = "rectangle";  // "rectangle" (built-in) or "gmsh"
  RectangleMeshOptions rectangle;
  GmshImportOptions gmsh;
};

struct HullConfig {
  bool enabled = true;
  std::string shape = "semi_ellipsoid";  // or "offset_table", "racing_shell", "wigley"
  // Semi-ellipsoid dimensions (paper section 4.1 defaults), metres.
  double length_m = 6.0, breadth_m = 0.8, height_m = 0.6;
  std::string offsets_csv;  // offset_table: path (relative to the case file)
  // racing_shell: "single", "quad", "eight" (hull/racing_shell_hull.h) or
  // "custom" with the four main dimensions at the design waterline.
  std::string racing_preset = "quad";
  double displaced_volume_m3 = 0.423, waterline_length_m = 13.26, waterline_beam_m = 0.437,
         draft_m = 0.155;
  // wigley (hull/wigley_hull.h): length_m, breadth_m, draft_m T below the
  // design waterline and the wall-sided freeboard above it, metres.
  double freeboard_m = 0.078125;
  // Psi samples per cell = r^2 (see contact/hull_samples.h); 1 for uzawa.
  int subgrid_refinement = 4;
  // Depth scale over which a Psi sample's skin becomes wetted in the hull's
  // wetted area (hull/hull_forces.h), metres; keeps the friction drag
  // continuous as samples touch the water.
  double waterline_depth_scale_m = 0.005;
};

struct TimeConfig {
  double dt_s = 0.02;
  double end_time_s = 10.0;
};

struct OutputConfig {
  double fields_interval_s = 0.0;     // VTK frames every ...; 0: final state only
  double probes_interval_s = 0.0;     // 0: every step
  std::vector<std::array<double, 2>> probes_m;
  // Wake half-angle measurement at the end of the run (model/wake_angle.h).
  bool wake_angle = false;
  double wake_y_min_m = 2.0, wake_y_max_m = 6.0;
  int wake_lines = 9;
  double wake_threshold = 0.3;
  std::string wake_method = "lobe_centroid";  // or "crest" (model/wake_angle.h)
  // Kelvin-pattern measurement at the end of the run (model/kelvin_wake.h):
  // half-angle of the cusp lines and transverse wavelength, distances from
  // the bow.
  bool kelvin_wake = false;
  KelvinWakeOptions kelvin;
  // Wave resistance of the towed hull: the time mean of the hull pressure's
  // force against the motion over the run's last `resistance_average_s`,
  // and C_w = R_w / (rho U^2 S / 2) on the reference area S (m^2; 0: the
  // shape's design wetted area, which only the Wigley hull knows).
  bool resistance = false;
  double resistance_average_s = 2.0;
  double resistance_reference_area_m2 = 0.0;
};

// How the gradients (adjoint/) run this case.
struct GradientConfig {
  // Memory for the adjoint sweep's checkpoints (states of the forward run it
  // reverses), MB; the binomial schedule recomputes between them
  // (adjoint/checkpointed_sweep.h).
  double checkpoint_memory_mb = 2048.0;
};

struct CaseConfig {
  std::string name = "case";
  std::string source_path;  // the TOML file it was read from
  MeshConfig mesh;
  FlowOptions flow;
  ContactSolverOptions contact;
  HullConfig hull;
  PrescribedMotionOptions motion;
  std::string frame = "inertial";  // or "boat_fixed" (paper section 4.4)
  TimeConfig time;
  double initial_level_m = 0.0;    // still-water level at t = 0
  OutputConfig output;
  GradientConfig gradient;
  // Present for a scull case ([boat] table): the hull is a free body.
  std::optional<ScullConfig> scull;
};

// Reads and validates; throws io::ConfigError naming key, value and range.
// case_text (optional) receives the file's text as read.
CaseConfig ReadCaseConfig(const std::string& path, std::string* case_text = nullptr);
CaseConfig ParseCaseConfig(const std::string& toml_text, const std::string& source_name);

std::unique_ptr<HullShape> MakeHullShape(const HullConfig& config);

// A case with a crew: time.dt_s = run.time_step_s if set, else stroke
// period / run.steps_per_stroke, and
// time.end_time_s = period x (run.fixed_strokes or run.max_strokes). Called
// by the parser and again whenever the stroke rate or the run changes.
void DeriveRowingTime(CaseConfig* config);

}  // namespace rowflow
