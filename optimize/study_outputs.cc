#include "optimize/study_outputs.h"

#include <fmt/format.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <exception>

#include "solver/io/atomic_file.h"

namespace rowflow::optimize {

namespace {

std::string Join(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i)
    s += (i == 0 ? "" : i + 1 == names.size() ? " and " : ", ") + names[i];
  return s;
}

// The shell's quoting of one argument.
std::string Quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

ReportOutcome RenderReport(const std::filesystem::path& data_path, const std::string& script,
                           const std::filesystem::path& html_path) {
  ReportOutcome out;
  const std::string cmd =
      fmt::format("python3 {} {} {}", Quoted(script), Quoted(data_path.string()), Quoted(html_path.string()));
  const int status = std::system(cmd.c_str());
  if (status == -1) {
    out.error = fmt::format("the report could not be started ({})", cmd);
  } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    out.error = WIFEXITED(status) ? fmt::format("the report script exited {} ({})", WEXITSTATUS(status), cmd)
                                  : fmt::format("the report script was ended by a signal ({})", cmd);
  } else if (!std::filesystem::exists(html_path)) {
    out.error = fmt::format("the report script exited 0 but {} does not exist", html_path.string());
  } else {
    out.ok = true;
  }
  return out;
}

ReportOutcome WriteAndRenderReport(const nlohmann::json& data, const std::filesystem::path& data_path,
                                   const std::string& script, const std::filesystem::path& html_path) {
  try {
    io::WriteJsonAtomically(data_path, data);
  } catch (const std::exception& e) {
    ReportOutcome out;
    out.error = fmt::format("the report's data could not be written: {}", e.what());
    return out;
  }
  return RenderReport(data_path, script, html_path);
}

std::string WrittenFilesLine(const std::filesystem::path& dir, const std::vector<std::string>& files,
                             std::filesystem::file_time_type run_started) {
  std::vector<std::string> written, missing;
  for (const std::string& f : files) {
    std::error_code ec;
    const auto when = std::filesystem::last_write_time(dir / f, ec);
    (!ec && when + std::chrono::milliseconds(20) >= run_started ? written : missing).push_back(f);
  }
  std::string line = written.empty() ? std::string("wrote nothing")
                                     : fmt::format("wrote {}/{}", dir.string(), Join(written));
  if (!missing.empty()) line += "; not written: " + Join(missing);
  return line;
}

}  // namespace rowflow::optimize
