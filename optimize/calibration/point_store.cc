#include "optimize/calibration/point_store.h"

#include <fmt/format.h>

#include <stdexcept>

#include "solver/io/checksum.h"
#include "solver/io/sealed_file.h"

namespace rowflow::calibration {

namespace {

constexpr char kKind[] = "rowflow calibration point";
constexpr int kVersion = 1;

std::string Bytes(const Eigen::VectorXd& z) {
  return std::string(reinterpret_cast<const char*>(z.data()), sizeof(double) * static_cast<size_t>(z.size()));
}

}  // namespace

PointStore::PointStore(std::filesystem::path dir, std::string key) : dir_(std::move(dir)), key_(std::move(key)) {
  std::filesystem::create_directories(dir_);
  // Temporaries of writes a killed run left (io/atomic_file.h: NAME.tmp.PID):
  // the run's directory lock means no other process is writing here.
  for (const auto& e : std::filesystem::directory_iterator(dir_))
    if (e.path().filename().string().find(".point.tmp.") != std::string::npos) std::filesystem::remove(e.path());
}

std::string PointStore::Header(const Eigen::VectorXd& z) const {
  return fmt::format("{}\n{}\n", key_.size(), key_) + fmt::format("{}\n", z.size()) + Bytes(z);
}

std::filesystem::path PointStore::PathOf(const Eigen::VectorXd& z) const {
  return dir_ / (io::ChecksumHex(key_ + '\n' + Bytes(z)) + ".point");
}

std::optional<std::string> PointStore::Load(const Eigen::VectorXd& z) {
  const std::filesystem::path path = PathOf(z);
  if (!std::filesystem::exists(path)) return std::nullopt;
  std::string payload;
  try {
    payload = io::ReadSealedFile(path, kKind, kVersion);
  } catch (const std::runtime_error&) {
    ++rejected_;
    return std::nullopt;
  }
  const std::string header = Header(z);
  if (payload.compare(0, header.size(), header) != 0) {
    ++rejected_;
    return std::nullopt;
  }
  ++loaded_;
  return payload.substr(header.size());
}

void PointStore::Save(const Eigen::VectorXd& z, const std::string& bytes) const {
  io::WriteSealedFile(PathOf(z), kKind, kVersion, Header(z) + bytes);
}

}  // namespace rowflow::calibration
