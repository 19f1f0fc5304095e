#include "optimize/batch/batch_evaluator.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "optimize/analytic_problems.h"

namespace rowflow::batch {
namespace {

namespace fs = std::filesystem;
using optimize::PointValues;

// The Ishigami function, failing where x1 > 2.0 (a model that leaves its
// range), counting its evaluations.
class CountingProblem final : public optimize::Problem {
 public:
  CountingProblem() : inner_(optimize::MakeAnalyticProblem("ishigami")) {}
  std::string name() const override { return "counting"; }
  const std::vector<optimize::DesignVariable>& variables() const override { return inner_->variables(); }
  const std::vector<optimize::ConstraintSpec>& constraints() const override { return inner_->constraints(); }
  std::string objective_name() const override { return "ishigami"; }
  std::string objective_unit() const override { return "1"; }
  bool maximize() const override { return false; }
  PointValues Evaluate(const Eigen::VectorXd& x, bool gradient) const override {
    ++calls;
    if (x[0] > 2.0) {
      PointValues v;
      v.message = "x1 above 2.0: the model leaves its range";
      return v;
    }
    return inner_->Evaluate(x, gradient);
  }
  mutable std::atomic<int> calls{0};

 private:
  std::unique_ptr<optimize::Problem> inner_;
};

std::vector<Eigen::VectorXd> Points(int n) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  std::vector<Eigen::VectorXd> p(n, Eigen::VectorXd(3));
  for (auto& x : p)
    for (int j = 0; j < 3; ++j) x[j] = u(rng);
  return p;
}

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rowflow_batch_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

BatchOptions Quiet(int threads) {
  BatchOptions o;
  o.threads = threads;
  o.progress_interval_s = 0.0;
  return o;
}

TEST(BatchEvaluator, SameValuesWhateverTheThreadsAndFailuresRecorded) {
  const auto points = Points(40);
  const SingleProcess group;
  std::vector<std::vector<PointValues>> runs;
  for (int threads : {1, 3}) {
    CountingProblem problem;
    RecordSet records(fs::path(), problem, "fp", false, group);
    BatchEvaluator batch(problem, group, records, Quiet(threads));
    BatchSummary s;
    runs.push_back(batch.Evaluate(points, true, "test", &s));
    EXPECT_EQ(problem.calls.load(), 40);
    EXPECT_EQ(s.points, 40);
    EXPECT_EQ(s.evaluated, 40);
    int expected_failed = 0;
    for (const auto& x : points) expected_failed += x[0] > 2.0;
    ASSERT_GT(expected_failed, 0);  // the set has failing points
    EXPECT_EQ(s.failed, expected_failed);
  }
  for (size_t i = 0; i < points.size(); ++i) {
    const PointValues &a = runs[0][i], &b = runs[1][i];
    ASSERT_EQ(a.ok, b.ok);
    if (!a.ok) {
      EXPECT_NE(a.message.find("leaves its range"), std::string::npos);
      continue;
    }
    EXPECT_EQ(a.objective, b.objective);  // bitwise
    EXPECT_EQ(a.objective_gradient, b.objective_gradient);
    EXPECT_EQ(a.objective, optimize::MakeAnalyticProblem("ishigami")->Evaluate(points[i], false).objective);
  }
}

TEST(BatchEvaluator, ResumesFromItsRecordWithoutEvaluatingAgain) {
  const fs::path dir = FreshDir("resume");
  const auto points = Points(12);
  const SingleProcess group;
  std::vector<PointValues> first;
  {
    CountingProblem problem;
    RecordSet records(dir, problem, "fp", false, group);
    BatchEvaluator batch(problem, group, records, Quiet(2));
    first = batch.Evaluate(points, false, "test");
  }
  // A run killed mid-line: the last line torn.
  const fs::path file = RecordSet::RankFile(dir, 0);
  const auto size = fs::file_size(file);
  fs::resize_file(file, size - 10);
  {
    CountingProblem problem;
    // Not resumed: refused, the record untouched.
    EXPECT_THROW(RecordSet(dir, problem, "fp", false, group), std::invalid_argument);
    EXPECT_EQ(fs::file_size(file), size - 10);
    // Another study's fingerprint: refused.
    EXPECT_THROW(RecordSet(dir, problem, "other", true, group), std::invalid_argument);
    RecordSet records(dir, problem, "fp", true, group);
    EXPECT_EQ(records.resumed(), 11);
    BatchEvaluator batch(problem, group, records, Quiet(2));
    BatchSummary s;
    const auto again = batch.Evaluate(points, false, "test", &s);
    EXPECT_EQ(problem.calls.load(), 1);  // only the torn one
    EXPECT_EQ(s.from_record, 11);
    EXPECT_EQ(s.evaluated, 1);
    for (size_t i = 0; i < points.size(); ++i) {
      EXPECT_EQ(again[i].ok, first[i].ok);
      EXPECT_EQ(again[i].objective, first[i].objective);
    }
    // Asked with gradients, the value-only entries do not answer.
    const auto with_gradient = batch.Evaluate({points[0]}, true, "test");
    EXPECT_EQ(problem.calls.load(), 2);
    EXPECT_EQ(with_gradient[0].has_gradient, first[0].ok);
  }
  // Another rank's file from an earlier run with more ranks is read too.
  fs::copy_file(RecordSet::RankFile(dir, 0), RecordSet::RankFile(dir, 3));
  fs::remove(RecordSet::RankFile(dir, 0));
  {
    CountingProblem problem;
    RecordSet records(dir, problem, "fp", true, group);
    BatchEvaluator batch(problem, group, records, Quiet(1));
    batch.Evaluate(points, false, "test");
    EXPECT_EQ(problem.calls.load(), 0);
  }
  fs::remove_all(dir);
}

TEST(BatchEvaluator, ReadOnlyRecordRefusesAppends) {
  const fs::path dir = FreshDir("readonly");
  CountingProblem problem;
  const SingleProcess group;
  { RecordSet records(dir, problem, "fp", false, group); }
  auto ro = optimize::EvaluationRecord::ReadOnly(RecordSet::RankFile(dir, 0), problem, "fp");
  EXPECT_THROW(ro->Append(Eigen::VectorXd::Zero(3), PointValues()), std::logic_error);
  fs::remove_all(dir);
}

TEST(BatchOptions, RefusesBadValuesByName) {
  std::string error;
  BatchOptions o;
  o.threads = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("threads = 0"), std::string::npos) << error;
  o.threads = 1;
  o.progress_interval_s = -1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("progress_interval_s"), std::string::npos) << error;
  // One process has the machine's hardware threads to itself.
  EXPECT_EQ(DefaultThreads(SingleProcess()), static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
}

}  // namespace
}  // namespace rowflow::batch
