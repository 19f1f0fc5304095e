// Files written by `rowflow simulate` into its output directory, all
// atomically (temporary file, then rename):
//   summary.json         case, options echoed, mesh, steps, timings,
//                        constraint statistics, volume bookkeeping, outputs
//   case.toml            the case file as run (re-run with it)
//   fields.pvd, fields/frame_NNNNN.vtu   eta, lambda, head, Psi, velocity
//   probes.csv           eta at the probe points, one row per sample time
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

#include "solver/io/csv_writer.h"
#include "solver/io/vtk_writer.h"
#include "solver/model/flow_run.h"

namespace rowflow {

nlohmann::json CaseConfigToJson(const CaseConfig& config);

// The case file text to store as DIR/case.toml so that it re-runs from DIR:
// files it references (offset table, Gmsh mesh) are copied into `dir` and
// their keys rewritten to the copies' names; without such files the text is
// kept verbatim.
std::string RerunnableCaseToml(const std::string& case_text, const CaseConfig& config,
                               const std::filesystem::path& dir);
nlohmann::json FlowRunSummaryToJson(const FlowRunSummary& summary);

class CaseOutputWriter {
 public:
  CaseOutputWriter(const FlowCase& flow_case, std::filesystem::path dir);
  // Records probes and writes field frames when their intervals are due.
  void OnStep(const StepRecord& record);
  void WriteFrame(const FlowState& state, double time_s);
  // Final frame, probes.csv, fields.pvd and summary.json.
  void Finish(const FlowState& final_state, const FlowRunSummary& summary);

 private:
  const FlowCase& case_;
  std::filesystem::path dir_;
  io::PvdCollection pvd_;
  io::CsvTimeSeries probes_;
  // With output.resistance: -F_x of the hull pressure every step
  // (resistance.csv), to judge how steady the averaging window is.
  io::CsvTimeSeries resistance_;
  CellFieldSampler sampler_;
  double next_frame_s_ = 0.0, next_probe_s_ = 0.0;
  double last_frame_time_s_ = -1.0;
  int frames_ = 0;
};

}  // namespace rowflow
