// The end of a study run: its HTML report rendered by a Python script from
// the JSON the run wrote, and the closing line that lists what was written.
// A run that cannot write or render its report still keeps the results it
// wrote before (result.json, calibrated.json, report.json): the failure is an
// error of the run, named in the returned message, and the closing line
// lists only the files that exist.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rowflow::optimize {

// What rendering the report did.
struct ReportOutcome {
  bool ok = false;     // the data was written, the script exited 0 and the HTML exists
  std::string error;   // empty when ok: which step failed and why
};

// Writes `data` to `data_path` atomically, then runs
// `python3 script data_path html_path`. Never throws: a failed write (a full
// disk, an I/O error) or script is the outcome's error.
ReportOutcome WriteAndRenderReport(const nlohmann::json& data, const std::filesystem::path& data_path,
                                   const std::string& script, const std::filesystem::path& html_path);

// Only the script step, for data already written.
ReportOutcome RenderReport(const std::filesystem::path& data_path, const std::string& script,
                           const std::filesystem::path& html_path);

// "wrote DIR/a, b and c" for the names among `files` that this run wrote (they
// exist in `dir`, last written at or after `run_started`: a resumed run's
// directory holds the previous run's files), followed by "; not written:
// x, y" for the others. `run_started` is file_time_type::clock::now() at the
// run's start; file systems stamp files from a coarser clock (one kernel
// tick, 1-10 ms, behind), so a file counts from 20 ms before it.
std::string WrittenFilesLine(const std::filesystem::path& dir, const std::vector<std::string>& files,
                             std::filesystem::file_time_type run_started);

}  // namespace rowflow::optimize
