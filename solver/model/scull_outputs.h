// Files of a scull run (rowflow simulate on a case with [boat]), written
// atomically into the output directory:
//   summary.json     case and scull options echoed, termination, strokes,
//                    per-stroke mean speeds, timings, outputs (units in names),
//                    the registry parameters as run (value, unit, bounds)
//   timeseries.csv   one row per step: time_s, surge_m, heave_m, pitch_deg,
//                    speed_m_s, wave/viscous/air drag, propulsive force,
//                    power per rower, wetted area, constraint iterations
//   case.toml        written by the caller before the run (re-runnable)
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

#include "solver/model/scull_run.h"

namespace rowflow {

nlohmann::json ScullConfigToJson(const ScullConfig& config);
void WriteScullOutputs(const std::filesystem::path& dir, const ScullModel& model,
                       const ScullRunSummary& summary);

}  // namespace rowflow
