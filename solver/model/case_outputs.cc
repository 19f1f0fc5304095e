#include "solver/model/case_outputs.h"

#include <fmt/format.h>

#include <cmath>

#include <toml++/toml.h>

#include <sstream>

#include "solver/io/atomic_file.h"

namespace rowflow {

namespace {
std::vector<std::string> ProbeColumns(const CaseConfig& c) {
  std::vector<std::string> cols = {"time_s"};
  for (size_t k = 0; k < c.output.probes_m.size(); ++k) cols.push_back(fmt::format("probe{}_eta_m", k));
  return cols;
}
}  // namespace

nlohmann::json CaseConfigToJson(const CaseConfig& c) {
  nlohmann::json j;
  j["name"] = c.name;
  j["source_path"] = c.source_path;
  j["frame"] = c.frame;
  const auto& r = c.mesh.rectangle;
  j["mesh"] = {{"source", c.mesh.source}};
  if (c.mesh.source == "gmsh") {
    j["mesh"]["file"] = c.mesh.gmsh.path;
    j["mesh"]["scale_to_m"] = c.mesh.gmsh.scale_to_m;
  } else {
    j["mesh"].update({{"x_min_m", r.x_min_m}, {"x_max_m", r.x_max_m}, {"y_min_m", r.y_min_m},
                      {"y_max_m", r.y_max_m}, {"spacing_m", r.spacing_m},
                      {"refine_spacing_m", r.refine_spacing_m},
                      {"west", BoundaryKindName(r.west)}, {"east", BoundaryKindName(r.east)},
                      {"south", BoundaryKindName(r.south)}, {"north", BoundaryKindName(r.north)}});
  }
  const FlowOptions& f = c.flow;
  j["flow"] = {{"gravity_m_s2", f.gravity_m_s2},
               {"density_kg_m3", f.density_kg_m3},
               {"depth_m", f.depth_m},
               {"num_layers", f.num_layers},
               {"theta", f.theta},
               {"horizontal_viscosity_m2_s", f.horizontal_viscosity_m2_s},
               {"vertical_viscosity_m2_s", f.vertical_viscosity_m2_s},
               {"chezy_m05_s", f.chezy_m05_s},
               {"backtrack_courant", f.backtrack_courant},
               {"surface_iterations", f.surface_iterations},
               {"sponge_width_m", f.sponge_width_m},
               {"sponge_rate_per_s", f.sponge_rate_per_s},
               {"pressure", f.pressure},
               {"nonhydrostatic_hull", f.nonhydrostatic_hull},
               {"semi_lagrangian", f.semi_lagrangian},
               {"semi_lagrangian_defect_damping", f.semi_lagrangian_defect_damping}};
  const ContactSolverOptions& k = c.contact;
  j["contact"] = {{"solver", k.type},
                  {"max_newton_iterations", k.max_newton_iterations},
                  {"pcg_relative_tolerance", k.pcg_relative_tolerance},
                  {"max_pcg_iterations", k.max_pcg_iterations},
                  {"uzawa_rho_m_s2", k.uzawa_rho_m_s2},
                  {"uzawa_epsilon", k.uzawa_epsilon},
                  {"max_uzawa_iterations", k.max_uzawa_iterations}};
  const HullConfig& h = c.hull;
  j["hull"] = {{"enabled", h.enabled}, {"shape", h.shape}, {"length_m", h.length_m},
               {"breadth_m", h.breadth_m}, {"height_m", h.height_m},
               {"offsets_csv", h.offsets_csv}, {"subgrid_refinement", h.subgrid_refinement}};
  if (h.shape == "wigley") {
    j["hull"].erase("height_m");
    j["hull"]["draft_m"] = h.draft_m;
    j["hull"]["freeboard_m"] = h.freeboard_m;
  }
  const PrescribedMotionOptions& m = c.motion;
  j["motion"] = {{"x0_m", m.x0_m}, {"y_m", m.y_m}, {"z_m", m.z_m}, {"speed_m_s", m.speed_m_s},
                 {"ramp_time_s", m.ramp_time_s}, {"z_start_m", m.z_start_m},
                 {"sink_time_s", m.sink_time_s}, {"heave_amplitude_m", m.heave_amplitude_m},
                 {"heave_period_s", m.heave_period_s}, {"pitch_deg", m.pitch_deg},
                 {"pitch_amplitude_deg", m.pitch_amplitude_deg},
                 {"pitch_period_s", m.pitch_period_s}};
  j["time"] = {{"dt_s", c.time.dt_s}, {"end_time_s", c.time.end_time_s}};
  j["initial"] = {{"level_m", c.initial_level_m}};
  j["output"] = {{"fields_interval_s", c.output.fields_interval_s},
                 {"probes_interval_s", c.output.probes_interval_s},
                 {"probes_m", c.output.probes_m},
                 {"wake_angle",
                  {{"enabled", c.output.wake_angle}, {"y_min_m", c.output.wake_y_min_m},
                   {"y_max_m", c.output.wake_y_max_m}, {"lines", c.output.wake_lines},
                   {"threshold", c.output.wake_threshold}, {"method", c.output.wake_method}}},
                 {"kelvin_wake",
                  {{"enabled", c.output.kelvin_wake}, {"d_min_m", c.output.kelvin.d_min_m},
                   {"d_max_m", c.output.kelvin.d_max_m}, {"sections", c.output.kelvin.sections},
                   {"half_width_m", c.output.kelvin.half_width_m}, {"y_inner_m", c.output.kelvin.y_inner_m},
                   {"sample_spacing_m", c.output.kelvin.sample_spacing_m},
                   {"envelope_window_m", c.output.kelvin.envelope_window_m},
                   {"threshold", c.output.kelvin.threshold}, {"cusp", c.output.kelvin.cusp},
                   {"flank_baseline_m", c.output.kelvin.flank_baseline_m}}},
                 {"resistance",
                  {{"enabled", c.output.resistance},
                   {"average_s", c.output.resistance_average_s},
                   {"reference_area_m2", c.output.resistance_reference_area_m2}}}};
  return j;
}

std::string RerunnableCaseToml(const std::string& text, const CaseConfig& c,
                               const std::filesystem::path& dir) {
  std::vector<std::pair<std::string, std::string>> files;  // (table.key, path)
  if (c.hull.enabled && c.hull.shape == "offset_table") files.push_back({"hull.offsets_csv", c.hull.offsets_csv});
  if (c.mesh.source == "gmsh") files.push_back({"mesh.file", c.mesh.gmsh.path});
  if (c.scull && !c.scull->crew.stroke.kinematics_csv.empty())
    files.push_back({"stroke.kinematics_csv", c.scull->crew.stroke.kinematics_csv});
  if (c.scull && c.scull->crew.oars.force_curve != "builtin")
    files.push_back({"oars.force_curve", c.scull->crew.oars.force_curve});
  if (files.empty()) return text;
  toml::table t = toml::parse(text, c.source_path);
  for (const auto& [key, path] : files) {
    const std::filesystem::path src(path);
    const std::string name = src.filename().string();
    std::filesystem::copy_file(src, dir / name, std::filesystem::copy_options::overwrite_existing);
    const std::string table = key.substr(0, key.find('.'));
    const std::string leaf = key.substr(key.find('.') + 1);
    t[table].as_table()->insert_or_assign(leaf, name);
  }
  std::ostringstream os;
  os << "# Case as run by rowflow simulate (from " << c.source_path
     << "); referenced files are copied beside it.\n"
     << t << "\n";
  return os.str();
}

nlohmann::json FlowRunSummaryToJson(const FlowRunSummary& s) {
  nlohmann::json j;
  j["termination"] = s.termination == FlowRunSummary::Termination::kCompleted ? "completed"
                     : s.termination == FlowRunSummary::Termination::kFailed  ? "failed"
                                                                              : "not_run";
  j["message"] = s.message;
  j["steps"] = s.steps;
  j["simulated_time_s"] = s.simulated_time_s;
  j["wall_time_s"] = s.wall_time_s;
  j["constraint"] = {{"mean_iterations", s.mean_iterations},
                     {"max_iterations", s.max_iterations},
                     {"mean_linear_solves", s.mean_linear_solves},
                     {"max_linear_solves", s.max_linear_solves},
                     {"mean_triangular_solves", s.mean_triangular_solves},
                     {"max_triangular_solves", s.max_triangular_solves},
                     {"mean_factorizations", s.mean_factorizations},
                     {"max_factorizations", s.max_factorizations},
                     {"max_residual_m3", s.max_residual_m3}};
  j["volume"] = {{"initial_m3", s.initial_volume_m3},
                 {"final_m3", s.final_volume_m3},
                 {"boundary_outflow_m3", s.boundary_outflow_m3},
                 {"error_relative", s.volume_error_relative}};
  j["outputs"] = s.outputs;
  if (!s.wake.crests_m.empty()) j["wake_crests_abs_y_x_m"] = s.wake.crests_m;
  if (!s.kelvin.cusp_points_m.empty()) j["kelvin_cusp_points_d_abs_y_m"] = s.kelvin.cusp_points_m;
  return j;
}

CaseOutputWriter::CaseOutputWriter(const FlowCase& fc, std::filesystem::path dir)
    : case_(fc),
      dir_(std::move(dir)),
      pvd_(dir_ / "fields.pvd"),
      probes_(ProbeColumns(fc.config())),
      resistance_({"time_s", "wave_resistance_N"}),
      sampler_(fc.mesh(), fc.step().locator()) {
  std::filesystem::create_directories(dir_ / "fields");
}

void CaseOutputWriter::WriteFrame(const FlowState& s, double t) {
  if (t == last_frame_time_s_) return;
  const Mesh& m = case_.mesh();
  std::vector<double> psi(m.num_cells(), std::nan(""));
  if (case_.has_hull()) {
    const HullPose pose = case_.PoseInFrame(t);
    for (int i = 0; i < m.num_cells(); ++i) {
      const Eigen::Vector2d c = m.cell_centroid(i);
      psi[i] = EvaluatePsi(*case_.hull_shape(), pose, c.x(), c.y(), nullptr);
    }
  }
  auto vec = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  const std::vector<io::CellField> scalars = {{"eta_m", vec(s.eta_m)},
                                              {"lambda_m2_s2", vec(s.lambda_m2_s2)},
                                              {"head_m", vec(s.head_m)},
                                              {"psi_m", psi}};
  const std::vector<io::CellVectorField> vectors = {
      {"depth_averaged_velocity_frame_m_s", case_.step().DepthAveragedVelocity(s)}};
  const std::string name = fmt::format("frame_{:05d}.vtu", frames_++);
  io::WriteFileAtomically(dir_ / "fields" / name, io::FormatVtu(m, scalars, vectors));
  pvd_.Add(t, "fields/" + name);
  pvd_.Write();
  last_frame_time_s_ = t;
}

void CaseOutputWriter::OnStep(const StepRecord& r) {
  const OutputConfig& o = case_.config().output;
  const double eps = 1e-9 * case_.config().time.dt_s;
  if (!o.probes_m.empty() && r.time_s + eps >= next_probe_s_) {
    const Eigen::VectorXd nodal = sampler_.NodalValues(r.state->eta_m);
    std::vector<double> row = {r.time_s};
    for (const auto& p : o.probes_m)
      row.push_back(sampler_.Sample(nodal, {p[0], p[1]}).value_or(std::nan("")));
    probes_.AddRow(row);
    next_probe_s_ = r.time_s + o.probes_interval_s;
  }
  if (r.wave_resistance_N) resistance_.AddRow({r.time_s, *r.wave_resistance_N});
  if (o.fields_interval_s > 0 && r.time_s + eps >= next_frame_s_) {
    WriteFrame(*r.state, r.time_s);
    next_frame_s_ = r.time_s + o.fields_interval_s;
  }
}

void CaseOutputWriter::Finish(const FlowState& s, const FlowRunSummary& summary) {
  WriteFrame(s, s.time_s);
  if (!case_.config().output.probes_m.empty()) probes_.WriteAtomically(dir_ / "probes.csv");
  if (case_.config().output.resistance) resistance_.WriteAtomically(dir_ / "resistance.csv");
  nlohmann::json j;
  j["case"] = case_.config().name;
  j["rowflow_version"] = "0.1.0";
  j["options"] = CaseConfigToJson(case_.config());
  const Mesh& m = case_.mesh();
  j["mesh"] = {{"cells", m.num_cells()}, {"edges", m.num_edges()}, {"nodes", m.num_nodes()},
               {"mean_edge_length_m", m.mean_edge_length_m()}};
  j["frames_written"] = frames_;
  j.update(FlowRunSummaryToJson(summary));
  if (summary.steps > 0)
    j["wall_time_per_step_per_cell_us"] = 1e6 * summary.wall_time_s / summary.steps / m.num_cells();
  io::WriteJsonAtomically(dir_ / "summary.json", j);
}

}  // namespace rowflow
