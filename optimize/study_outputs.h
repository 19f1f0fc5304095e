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

// "wrote DIR/a, b and c" for the names among `files` that exist in `dir`,
// followed by "; not written: x, y" for those that do not.
std::string WrittenFilesLine(const std::filesystem::path& dir, const std::vector<std::string>& files);

}  // namespace rowflow::optimize
