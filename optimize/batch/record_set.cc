#include "optimize/batch/record_set.h"

#include <fmt/format.h>

#include <regex>
#include <stdexcept>

namespace rowflow::batch {

namespace fs = std::filesystem;
using optimize::EvaluationEntry;
using optimize::EvaluationRecord;

namespace {

// rank_<r>.csv files in `dir`, by rank.
std::vector<std::pair<int, fs::path>> RankFiles(const fs::path& dir) {
  std::vector<std::pair<int, fs::path>> files;
  if (!fs::is_directory(dir)) return files;
  static const std::regex name(R"(rank_([0-9]+)\.csv)");
  for (const auto& e : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string f = e.path().filename().string();
    if (std::regex_match(f, m, name)) files.emplace_back(std::stoi(m[1]), e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

fs::path RecordSet::RankFile(const fs::path& dir, int rank) { return dir / fmt::format("rank_{}.csv", rank); }

RecordSet::RecordSet(const fs::path& dir, const optimize::Problem& problem, const std::string& fingerprint,
                     bool resume, const ProcessGroup& group) {
  if (dir.empty()) {
    own_ = std::make_unique<EvaluationRecord>(fs::path(), problem, fingerprint, false);
    return;
  }
  const auto before = RankFiles(dir);
  if (!resume && !before.empty())
    throw std::invalid_argument(fmt::format("{} holds evaluation records ({}): resume them (--resume) or choose "
                                            "another output directory",
                                            dir.string(), before.front().second.filename().string()));
  group.Barrier();  // every rank has looked before any writes
  fs::create_directories(dir);
  const fs::path mine = RankFile(dir, group.rank());
  own_ = std::make_unique<EvaluationRecord>(mine, problem, fingerprint, resume && fs::exists(mine));
  group.Barrier();  // every rank's file exists, torn lines dropped
  for (const auto& [rank, path] : RankFiles(dir))
    if (rank != group.rank()) others_.push_back(EvaluationRecord::ReadOnly(path, problem, fingerprint));
}

const EvaluationEntry* RecordSet::Find(const Eigen::VectorXd& x, bool gradient) const {
  if (const EvaluationEntry* e = own_->Find(x, gradient)) return e;
  for (const auto& r : others_)
    if (const EvaluationEntry* e = r->Find(x, gradient)) return e;
  return nullptr;
}

const EvaluationEntry& RecordSet::Append(const Eigen::VectorXd& x, const optimize::PointValues& values) {
  return own_->Append(x, values);
}

int RecordSet::resumed() const {
  int n = own_->resumed();
  for (const auto& r : others_) n += r->resumed();
  return n;
}

}  // namespace rowflow::batch
