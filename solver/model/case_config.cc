#include "solver/model/case_config.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "solver/hull/offset_table_hull.h"
#include "solver/hull/racing_shell_hull.h"
#include "solver/hull/semi_ellipsoid_hull.h"
#include "solver/hull/wigley_hull.h"
#include "solver/io/config_reader.h"
#include "solver/model/boat_class.h"

namespace rowflow {

namespace {

BoundaryKind ReadKind(io::ConfigTable& t, const std::string& key, BoundaryKind fallback) {
  const std::string v = t.GetString(key, BoundaryKindName(fallback), {"wall", "open"});
  return v == "open" ? BoundaryKind::kOpen : BoundaryKind::kWall;
}

// [mesh]: the rectangle or a Gmsh file, its boundaries.
void ParseMeshTable(io::ConfigTable& root, const std::string& source_path, CaseConfig* c) {
  const std::string& src = root.source();
  io::ConfigTable m = root.Table("mesh");
  c->mesh.source = m.GetString("source", "rectangle", {"rectangle", "gmsh"});
  RectangleMeshOptions& r = c->mesh.rectangle;
  r.x_min_m = m.GetDouble("x_min_m", r.x_min_m, -1e5, 1e5);
  r.x_max_m = m.GetDouble("x_max_m", r.x_max_m, -1e5, 1e5);
  r.y_min_m = m.GetDouble("y_min_m", r.y_min_m, -1e5, 1e5);
  r.y_max_m = m.GetDouble("y_max_m", r.y_max_m, -1e5, 1e5);
  r.spacing_m = m.GetDouble("spacing_m", r.spacing_m, 1e-4, 1e4);
  r.refine_spacing_m = m.GetDouble("refine_spacing_m", 0.0, 0.0, 1e4);
  r.refine_x_min_m = m.GetDouble("refine_x_min_m", r.refine_x_min_m, -1e5, 1e5);
  r.refine_x_max_m = m.GetDouble("refine_x_max_m", r.refine_x_max_m, -1e5, 1e5);
  r.refine_y_min_m = m.GetDouble("refine_y_min_m", r.refine_y_min_m, -1e5, 1e5);
  r.refine_y_max_m = m.GetDouble("refine_y_max_m", r.refine_y_max_m, -1e5, 1e5);
  r.grading_length_m = m.GetDouble("grading_length_m", r.grading_length_m, 1e-4, 1e5);
  r.west = ReadKind(m, "west", r.west);
  r.east = ReadKind(m, "east", r.east);
  r.south = ReadKind(m, "south", r.south);
  r.north = ReadKind(m, "north", r.north);
  if (c->mesh.source == "gmsh") {
    c->mesh.gmsh.path = m.RequireString("file");
    const std::filesystem::path p(c->mesh.gmsh.path);
    if (p.is_relative())
      c->mesh.gmsh.path = (std::filesystem::path(source_path).parent_path() / p).string();
    c->mesh.gmsh.scale_to_m = m.GetDouble("scale_to_m", 1.0, 1e-9, 1e9);
    c->mesh.gmsh.default_kind = ReadKind(m, "default_boundary", BoundaryKind::kWall);
    io::CheckOptions(c->mesh.gmsh, src);
  } else {
    io::CheckOptions(r, src);
  }
}

// [flow]: the water, the layers, the scheme and its friction.
void ParseFlowTable(io::ConfigTable& root, CaseConfig* c) {
  const std::string& src = root.source();
  io::ConfigTable f = root.Table("flow");
  FlowOptions& o = c->flow;
  o.gravity_m_s2 = f.GetDouble("gravity_m_s2", o.gravity_m_s2, 0.1, 100);
  o.depth_m = f.GetDouble("depth_m", o.depth_m, 1e-3, 1e4);
  o.density_kg_m3 = f.GetDouble("density_kg_m3", o.density_kg_m3, 1.0, 1e5);
  o.num_layers = f.GetInt("num_layers", o.num_layers, 1, 200);
  o.theta = f.GetDouble("theta", o.theta, 0.5, 1.0);
  o.horizontal_viscosity_m2_s =
      f.GetDouble("horizontal_viscosity_m2_s", o.horizontal_viscosity_m2_s, 0, 1e3);
  o.vertical_viscosity_m2_s =
      f.GetDouble("vertical_viscosity_m2_s", o.vertical_viscosity_m2_s, 0, 1e3);
  o.chezy_m05_s = f.GetDouble("chezy_m05_s", o.chezy_m05_s, 0, 1e4);
  o.chezy_regularization_m_s =
      f.GetDouble("chezy_regularization_m_s", o.chezy_regularization_m_s, 0, 1);
  o.backtrack_courant = f.GetDouble("backtrack_courant", o.backtrack_courant, 0.01, 10);
  o.semi_lagrangian = f.GetString("semi_lagrangian", o.semi_lagrangian, {"smoothing", "exact_at_rest", "maccormack"});
  o.explicit_flux_velocity =
      f.GetString("explicit_flux_velocity", o.explicit_flux_velocity, {"edge", "advected"});
  o.semi_lagrangian_defect_damping =
      f.GetDouble("semi_lagrangian_defect_damping", o.semi_lagrangian_defect_damping, 0.0, 1.0);
  o.surface_iterations = f.GetInt("surface_iterations", o.surface_iterations, 1, 10);
  o.sponge_width_m = f.GetDouble("sponge_width_m", o.sponge_width_m, 0, 1e5);
  o.sponge_rate_per_s = f.GetDouble("sponge_rate_per_s", o.sponge_rate_per_s, 0, 1e3);
  o.pressure = f.GetString("pressure", o.pressure, {"hydrostatic", "nonhydrostatic"});
  o.nonhydrostatic_hull = f.GetString("nonhydrostatic_hull", o.nonhydrostatic_hull, {"split", "rigid_lid"});
  o.nonhydrostatic_tolerance =
      f.GetDouble("nonhydrostatic_tolerance", o.nonhydrostatic_tolerance, 1e-16, 1e-2);
  o.nonhydrostatic_max_iterations =
      f.GetInt("nonhydrostatic_max_iterations", o.nonhydrostatic_max_iterations, 1, 100000);
  o.nonhydrostatic_refactor_iterations =
      f.GetInt("nonhydrostatic_refactor_iterations", o.nonhydrostatic_refactor_iterations, 0, 100000);
  o.nonhydrostatic_refactor_contact_changes = f.GetInt(
      "nonhydrostatic_refactor_contact_changes", o.nonhydrostatic_refactor_contact_changes, 0, 100000);
  io::CheckOptions(o, src);
}

// [contact]: the solver of the hull constraint eta <= psi.
void ParseContactTable(io::ConfigTable& root, CaseConfig* c) {
  const std::string& src = root.source();
  io::ConfigTable k = root.Table("contact");
  ContactSolverOptions& o = c->contact;
  o.type = k.GetString("solver", o.type, {"active_set", "uzawa"});
  o.max_newton_iterations = k.GetInt("max_newton_iterations", o.max_newton_iterations, 1, 1000);
  o.max_pcg_iterations = k.GetInt("max_pcg_iterations", o.max_pcg_iterations, 0, 1000);
  o.uzawa_rho_m_s2 = k.GetDouble("uzawa_rho_m_s2", o.uzawa_rho_m_s2, 1e-6, 19.62);
  o.uzawa_epsilon = k.GetDouble("uzawa_epsilon", o.uzawa_epsilon, 1e-16, 1e3);
  o.max_uzawa_iterations = k.GetInt("max_uzawa_iterations", o.max_uzawa_iterations, 1, 1000000);
  io::CheckOptions(o, src);
}

// [hull]: the shape (a [boat] class brings its racing-shell preset).
void ParseHullTable(io::ConfigTable& root, const std::string& source_path, CaseConfig* c) {
  const std::string& src = root.source();
  io::ConfigTable h = root.Table("hull");
  HullConfig& o = c->hull;
  o.enabled = h.GetBool("enabled", o.enabled);
  // A [boat] class brings its racing-shell preset.
  const BoatClass* boat_class =
      root.Has("boat") ? FindBoatClass(root.Table("boat").GetString("class", "")) : nullptr;
  if (boat_class) {
    o.shape = "racing_shell";
    o.racing_preset = boat_class->hull_preset;
  }
  o.shape = h.GetString("shape", o.shape,
                        {"semi_ellipsoid", "offset_table", "racing_shell", "wigley"});
  if (o.shape == "wigley") {
    // The standard form (L / B = 10, L / T = 16) of the given length.
    o.length_m = h.GetDouble("length_m", 2.5, 0.01, 100);
    o.breadth_m = h.GetDouble("breadth_m", o.length_m / 10, 0.001, 100);
    o.draft_m = h.GetDouble("draft_m", o.length_m / 16, 0.001, 100);
    o.freeboard_m = h.GetDouble("freeboard_m", o.draft_m / 2, 0.0, 100);
  }
  if (o.shape == "racing_shell") {
    o.racing_preset =
        h.GetString("preset", o.racing_preset, {"single", "double", "quad", "eight", "custom"});
    if (o.racing_preset == "custom") {
      o.displaced_volume_m3 = h.RequireDouble("displaced_volume_m3", 1e-4, 100);
      o.waterline_length_m = h.RequireDouble("waterline_length_m", 0.1, 100);
      o.waterline_beam_m = h.RequireDouble("waterline_beam_m", 0.01, 10);
      o.draft_m = h.RequireDouble("draft_m", 0.01, 10);
    }
  }
  if (o.shape != "wigley") {
    o.length_m = h.GetDouble("length_m", o.length_m, 0.01, 100);
    o.breadth_m = h.GetDouble("breadth_m", o.breadth_m, 0.01, 100);
    o.height_m = h.GetDouble("height_m", o.height_m, 0.001, 100);
  }
  o.subgrid_refinement = h.GetInt("subgrid_refinement", o.subgrid_refinement, 1, 16);
  o.waterline_depth_scale_m =
      h.GetDouble("waterline_depth_scale_m", o.waterline_depth_scale_m, 0, 1);
  if (o.shape == "offset_table") {
    o.offsets_csv = h.RequireString("offsets_csv");
    const std::filesystem::path p(o.offsets_csv);
    if (p.is_relative())
      o.offsets_csv = (std::filesystem::path(source_path).parent_path() / p).string();
  }
  if (o.enabled && c->contact.type == "uzawa" && o.subgrid_refinement != 1)
    throw io::ConfigError(fmt::format(
        "{}: hull.subgrid_refinement = {} must be 1 with contact.solver = \"uzawa\" (Uzawa "
        "enforces one Psi sample per cell)",
        src, o.subgrid_refinement));
}

// [motion]: the towed hull's prescribed motion.
void ParseMotionTable(io::ConfigTable& root, CaseConfig* c) {
  const std::string& src = root.source();
  io::ConfigTable m = root.Table("motion");
  PrescribedMotionOptions& o = c->motion;
  o.x0_m = m.GetDouble("x0_m", o.x0_m, -1e5, 1e5);
  o.y_m = m.GetDouble("y_m", o.y_m, -1e5, 1e5);
  o.z_m = m.GetDouble("z_m", o.z_m, -100, 100);
  o.speed_m_s = m.GetDouble("speed_m_s", o.speed_m_s, 0, 30);
  o.ramp_time_s = m.GetDouble("ramp_time_s", o.ramp_time_s, 0, 1e4);
  o.sink_time_s = m.GetDouble("sink_time_s", o.sink_time_s, 0, 1e4);
  o.z_start_m = m.GetDouble("z_start_m", o.z_m, -100, 100);
  o.heave_amplitude_m = m.GetDouble("heave_amplitude_m", o.heave_amplitude_m, 0, 10);
  o.heave_period_s = m.GetDouble("heave_period_s", o.heave_period_s, 1e-3, 1e4);
  o.pitch_deg = m.GetDouble("pitch_deg", o.pitch_deg, -10, 10);
  o.pitch_amplitude_deg = m.GetDouble("pitch_amplitude_deg", o.pitch_amplitude_deg, 0, 10);
  o.pitch_period_s = m.GetDouble("pitch_period_s", o.pitch_period_s, 1e-3, 1e4);
  io::CheckOptions(o, src);
}

// [output]: fields, probes, the wake angle and the Kelvin wake.
void ParseOutputTable(io::ConfigTable& root, CaseConfig* c) {
  const std::string& src = root.source();
  io::ConfigTable o = root.Table("output");
  OutputConfig& out = c->output;
  out.fields_interval_s = o.GetDouble("fields_interval_s", 0.0, 0.0, 1e7);
  out.probes_interval_s = o.GetDouble("probes_interval_s", 0.0, 0.0, 1e7);
  out.probes_m = o.GetPoints("probes_m");
  io::ConfigTable w = o.Table("wake_angle");
  out.wake_angle = w.GetBool("enabled", false);
  out.wake_y_min_m = w.GetDouble("y_min_m", out.wake_y_min_m, 0.0, 1e5);
  out.wake_y_max_m = w.GetDouble("y_max_m", out.wake_y_max_m, 0.0, 1e5);
  out.wake_lines = w.GetInt("lines", out.wake_lines, 2, 1000);
  out.wake_threshold = w.GetDouble("threshold", out.wake_threshold, 0.01, 0.99);
  out.wake_method = w.GetString("method", out.wake_method, {"lobe_centroid", "crest"});
  if (!(out.wake_y_max_m > out.wake_y_min_m))
    throw io::ConfigError(fmt::format(
        "{}: output.wake_angle.y_max_m = {} must exceed output.wake_angle.y_min_m = {}", src,
        out.wake_y_max_m, out.wake_y_min_m));
  io::ConfigTable kw = o.Table("kelvin_wake");
  KelvinWakeOptions& ko = out.kelvin;
  out.kelvin_wake = kw.GetBool("enabled", false);
  ko.d_min_m = kw.GetDouble("d_min_m", ko.d_min_m, 0.0, 1e4);
  ko.d_max_m = kw.GetDouble("d_max_m", ko.d_max_m, 0.0, 1e4);
  ko.sections = kw.GetInt("sections", ko.sections, 2, 1000);
  ko.half_width_m = kw.GetDouble("half_width_m", ko.half_width_m, 0.0, 1e4);
  ko.y_inner_m = kw.GetDouble("y_inner_m", ko.y_inner_m, 0.0, 1e4);
  ko.sample_spacing_m = kw.GetDouble("sample_spacing_m", ko.sample_spacing_m, 1e-4, 10.0);
  ko.envelope_window_m = kw.GetDouble("envelope_window_m", ko.envelope_window_m, 0.0, 1e3);
  ko.threshold = kw.GetDouble("threshold", ko.threshold, 0.01, 0.99);
  ko.cusp = kw.GetString("cusp", ko.cusp, {"outermost_maximum", "outer_flank"});
  ko.flank_baseline_m = kw.GetDouble("flank_baseline_m", ko.flank_baseline_m, 1e-4, 1e4);
  std::string error;
  if (!ko.IsValid(&error)) throw io::ConfigError(fmt::format("{}: {}", src, error));
  io::ConfigTable rs = o.Table("resistance");
  out.resistance = rs.GetBool("enabled", false);
  out.resistance_average_s = rs.GetDouble("average_s", out.resistance_average_s, 0.0, 1e6);
  out.resistance_reference_area_m2 =
      rs.GetDouble("reference_area_m2", out.resistance_reference_area_m2, 0.0, 1e6);
}

CaseConfig Parse(io::ConfigTable root, const std::string& source_path) {
  CaseConfig c;
  c.source_path = source_path;
  const std::string& src = root.source();
  c.name = root.GetString("name", "case");
  c.frame = root.GetString("frame", "inertial", {"inertial", "boat_fixed"});

  ParseMeshTable(root, source_path, &c);
  ParseFlowTable(root, &c);
  ParseContactTable(root, &c);
  ParseHullTable(root, source_path, &c);
  ParseMotionTable(root, &c);
  if (root.Has("boat")) {
    c.scull.emplace();
    ParseScullConfig(root, std::filesystem::path(source_path).parent_path().string(),
                     c.flow.gravity_m_s2, &*c.scull);
    c.scull->crew.oars.blade.density_kg_m3 = c.flow.density_kg_m3;
    if (!c.hull.enabled)
      throw io::ConfigError(src + ": a scull case ([boat]) needs hull.enabled = true");
  }
  if (c.scull && !c.scull->crew.rowers.empty()) {
    // Rowing: dt is an integer fraction of the stroke period.
    DeriveRowingTime(&c);
    if (root.Has("time"))
      throw io::ConfigError(src + ": [time] is set by [run] (steps_per_stroke, max_strokes or "
                                  "fixed_strokes) in a case with a crew; remove it");
  } else {
    io::ConfigTable t = root.Table("time");
    c.time.dt_s = t.RequireDouble("dt_s", 1e-6, 100);
    c.time.end_time_s = t.RequireDouble("end_time_s", 0, 1e7);
    if (c.time.end_time_s / c.time.dt_s > 1e8)
      throw io::ConfigError(fmt::format("{}: time.end_time_s / time.dt_s = {:.3g} steps exceeds 1e8",
                                        src, c.time.end_time_s / c.time.dt_s));
  }
  {
    io::ConfigTable i = root.Table("initial");
    c.initial_level_m = i.GetDouble("level_m", 0.0, -100, 100);
  }
  ParseOutputTable(root, &c);
  {
    io::ConfigTable g = root.Table("gradient");
    c.gradient.checkpoint_memory_mb =
        g.GetDouble("checkpoint_memory_mb", c.gradient.checkpoint_memory_mb, 1.0, 1e7);
  }
  root.CheckNoUnknownKeys();
  if (c.output.resistance && (!c.hull.enabled || c.scull))
    throw io::ConfigError(src + ": output.resistance needs a towed hull (hull.enabled = true, "
                                "no [boat])");
  // Hull files are read now so that a bad offset table stops before any run.
  if (c.hull.enabled) {
    std::unique_ptr<HullShape> shape;
    try {
      shape = MakeHullShape(c.hull);
    } catch (const std::invalid_argument& e) {
      throw io::ConfigError(fmt::format("{}: hull: {}", src, e.what()));
    }
    if (c.output.resistance && c.output.resistance_reference_area_m2 == 0.0 &&
        !shape->DesignWettedArea_m2())
      throw io::ConfigError(fmt::format(
          "{}: output.resistance.reference_area_m2 = 0 (the design wetted area) is not known for "
          "hull.shape = \"{}\"; give it (> 0 m^2)",
          src, c.hull.shape));
  }
  if (c.output.resistance && !(c.output.resistance_average_s <= c.time.end_time_s))
    throw io::ConfigError(fmt::format("{}: output.resistance.average_s = {} exceeds time.end_time_s = {}",
                                      src, c.output.resistance_average_s, c.time.end_time_s));
  return c;
}

}  // namespace

CaseConfig ParseCaseConfig(const std::string& text, const std::string& source_name) {
  return Parse(io::ConfigTable::FromString(text, source_name), source_name);
}

CaseConfig ReadCaseConfig(const std::string& path, std::string* case_text) {
  std::ifstream in(path);
  if (!in) throw io::ConfigError(fmt::format("cannot read case file '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (case_text) *case_text = text;
  return Parse(io::ConfigTable::FromString(text, path), path);
}

void DeriveRowingTime(CaseConfig* c) {
  const ScullConfig& s = *c->scull;
  const double period = s.crew.stroke.period_s();
  c->time.dt_s = s.time_step_s > 0 ? s.time_step_s : period / s.steps_per_stroke;
  c->time.end_time_s = period * (s.fixed_strokes > 0 ? s.fixed_strokes : s.max_strokes);
}

std::unique_ptr<HullShape> MakeHullShape(const HullConfig& c) {
  if (c.shape == "wigley")
    return std::make_unique<WigleyHull>(c.length_m, c.breadth_m, c.draft_m, c.freeboard_m);
  if (c.shape == "offset_table")
    return std::make_unique<OffsetTableHull>(OffsetTableHull::FromCsv(c.offsets_csv));
  if (c.shape == "racing_shell") {
    if (c.racing_preset == "single")
      return std::make_unique<RacingShellHull>(RacingShellHull::EmpacherSingle());
    if (c.racing_preset == "eight") return std::make_unique<RacingShellHull>(RacingShellHull::Eight());
    if (c.racing_preset == "quad") return std::make_unique<RacingShellHull>(RacingShellHull::Quad());
    if (c.racing_preset == "double")
      return std::make_unique<RacingShellHull>(RacingShellHull::Double());
    RacingShellDimensions d;
    d.displaced_volume_m3 = c.displaced_volume_m3;
    d.waterline_length_m = c.waterline_length_m;
    d.waterline_beam_m = c.waterline_beam_m;
    d.draft_m = c.draft_m;
    return std::make_unique<RacingShellHull>(RacingShellHull::Fit(d));
  }
  return std::make_unique<SemiEllipsoidHull>(c.length_m, c.breadth_m, c.height_m);
}

}  // namespace rowflow
