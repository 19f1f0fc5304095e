// Writes the seeds of the binary and generated corpora with the project's
// own writers: fuzz_make_seeds OUT_DIR writes OUT_DIR/<harness>/<seed> for
// sealed_file, scull_checkpoint, evaluation_line, evaluation_file,
// wave_frames and wave_gauges. Run by hand when a format changes; the
// output is checked in under tests/fuzz/corpus/.
#include <netcdf.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "optimize/analytic_problems.h"
#include "optimize/calibration/wave_frames.h"
#include "optimize/calibration/wave_gauges.h"
#include "optimize/evaluation_record.h"
#include "solver/io/sealed_file.h"
#include "solver/model/case_config.h"
#include "solver/model/scull_checkpoint.h"
#include "solver/model/scull_model.h"
#include "tests/fuzz/fuzz_support.h"

namespace fs = std::filesystem;
using namespace rowflow;

namespace {

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteBytes(const fs::path& p, const std::string& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

void Nc(int status) {
  if (status != NC_NOERR) throw std::runtime_error(nc_strerror(status));
}

// The frames of WriteWaveFrames' layout in the classic format (CDF-1):
// a smaller, simpler file than NetCDF-4 for the fuzzer to start from.
void WriteClassicFrames(const fs::path& p, const calibration::WaveFrames& f) {
  int id, dt, dy, dx, vt, vy, vx, ve;
  Nc(nc_create(p.c_str(), NC_CLOBBER, &id));
  Nc(nc_def_dim(id, "time", f.nt(), &dt));
  Nc(nc_def_dim(id, "y", f.ny(), &dy));
  Nc(nc_def_dim(id, "x", f.nx(), &dx));
  Nc(nc_def_var(id, "time", NC_DOUBLE, 1, &dt, &vt));
  Nc(nc_def_var(id, "y", NC_DOUBLE, 1, &dy, &vy));
  Nc(nc_def_var(id, "x", NC_DOUBLE, 1, &dx, &vx));
  const int dims[3] = {dt, dy, dx};
  Nc(nc_def_var(id, "eta", NC_FLOAT, 3, dims, &ve));
  Nc(nc_put_att_text(id, NC_GLOBAL, "frame", 10, "boat_fixed"));
  Nc(nc_put_att_text(id, vt, "units", 1, "s"));
  Nc(nc_put_att_text(id, vy, "units", 1, "m"));
  Nc(nc_put_att_text(id, vx, "units", 1, "m"));
  Nc(nc_put_att_text(id, ve, "units", 1, "m"));
  const double missing = -9.0;
  Nc(nc_put_att_double(id, ve, "missing_value", NC_FLOAT, 1, &missing));
  Nc(nc_put_att_double(id, ve, "standard_deviation_m", NC_DOUBLE, 1, &f.standard_deviation_m));
  Nc(nc_enddef(id));
  Nc(nc_put_var_double(id, vt, f.time_s.data()));
  Nc(nc_put_var_double(id, vy, f.y_m.data()));
  Nc(nc_put_var_double(id, vx, f.x_m.data()));
  std::vector<double> eta = f.eta_m;
  for (double& v : eta)
    if (std::isnan(v)) v = missing;
  Nc(nc_put_var_double(id, ve, eta.data()));
  Nc(nc_close(id));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path tmp = fs::temp_directory_path() / ("rowflow-fuzz-seeds-" + std::to_string(::getpid()));
  fs::create_directories(tmp);

  // Checkpoints: the surge-only quad's initial state, and one moved on.
  {
    const ScullModel model(ParseCaseConfig(fuzz::SurgeOnlyQuadCase(), "surge_only_quad.toml"));
    ScullState state = model.InitialState();
    int k = 0;
    for (const char* name : {"initial", "moved"}) {
      if (k++ == 1) state.q[0] = 1.25;
      const fs::path p = tmp / "checkpoint.bin";
      WriteScullCheckpoint(p, model, state);
      const std::string bytes = ReadBytes(p);
      WriteBytes(out / "sealed_file" / (std::string(name) + ".checkpoint"), bytes);
      WriteBytes(out / "scull_checkpoint" / (std::string(name) + ".payload"),
                 io::Unseal(bytes, fuzz::kCheckpointKind, fuzz::kCheckpointVersion, p.string()));
    }
  }

  // Evaluation records: a gradient evaluation, a plain one and a failure.
  {
    const std::unique_ptr<optimize::Problem> problem = optimize::MakeAnalyticProblem(fuzz::kRecordProblem);
    const fs::path p = tmp / "history.csv";
    optimize::EvaluationRecord record(p, *problem, fuzz::kRecordFingerprint, false);
    const Eigen::VectorXd x0 = problem->initial_point();
    record.Append(x0, optimize::EvaluateTimed(*problem, x0, true));
    record.Append(0.5 * x0, optimize::EvaluateTimed(*problem, 0.5 * x0, false));
    optimize::PointValues failed;
    failed.ok = false;
    failed.message = "the model failed: \"quoted\", with a comma";
    failed.constraints = Eigen::VectorXd::Zero(problem->num_constraints());
    record.Append(-0.25 * x0, failed);
    const std::string text = ReadBytes(p);
    WriteBytes(out / "evaluation_file" / "history.raw", std::string(1, '\0') + text);
    // A torn last line (a run killed mid-write).
    WriteBytes(out / "evaluation_file" / "torn.raw", std::string(1, '\0') + text.substr(0, text.size() - 20));
    WriteBytes(out / "evaluation_file" / "history.resign", std::string(1, '\1') + text);
    int k = 0;
    for (const auto* e : record.entries()) {
      std::string line = record.FormatLine(*e);
      line.pop_back();
      const std::string name = "entry" + std::to_string(k++);
      WriteBytes(out / "evaluation_line" / (name + ".raw"), std::string(1, '\0') + line);
      WriteBytes(out / "evaluation_line" / (name + ".resign"), std::string(1, '\1') + line.substr(0, line.rfind(',')));
    }
  }

  // Wave frames: 2 frames of 3 x 4 pixels, one missing, NetCDF-4 and classic.
  {
    calibration::WaveFrames f;
    f.frame = "earth_fixed";
    f.time_s = {0.0, 0.04};
    f.y_m = {-1.0, 0.0, 1.0};
    f.x_m = {0.0, 0.5, 1.0, 1.5};
    for (size_t i = 0; i < f.nt() * f.ny() * f.nx(); ++i) f.eta_m.push_back(0.001 * static_cast<double>(i));
    f.eta_m[5] = std::numeric_limits<double>::quiet_NaN();
    f.standard_deviation_m = 0.002;
    calibration::WriteWaveFrames(tmp / "frames.nc", f);
    WriteBytes(out / "wave_frames" / "netcdf4.nc", ReadBytes(tmp / "frames.nc"));
    WriteClassicFrames(tmp / "classic.nc", f);
    WriteBytes(out / "wave_frames" / "classic.nc", ReadBytes(tmp / "classic.nc"));
  }

  // Wave gauges g1 and g2 (the wave_gauges harness's), one value missing.
  {
    calibration::WaveGaugeSeries s;
    s.gauges = {{"g1", 0.0, 0.0}, {"g2", 1.0, -0.5}};
    s.time_s = {0.0, 0.1, 0.2};
    s.eta_m = {0.01, -0.02, 0.015, std::numeric_limits<double>::quiet_NaN(), 0.0, 0.003};
    calibration::WriteWaveGauges(tmp / "gauges.csv", s);
    WriteBytes(out / "wave_gauges" / "written.csv", ReadBytes(tmp / "gauges.csv"));
  }

  fs::remove_all(tmp);
  std::printf("seeds written under %s\n", out.c_str());
  return 0;
}
