// The evaluation record: values read back bit for bit, torn lines dropped,
// foreign records refused, and an optimization killed with SIGKILL resumed
// to the same optimum, bit for bit, without repeating finished evaluations.
#include "optimize/evaluation_record.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "optimize/analytic_problems.h"
#include "optimize/nlopt_driver.h"

namespace rowflow::optimize {
namespace {

namespace fs = std::filesystem;

class EvaluationRecordTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           fmt::format("rowflow_record_{}_{}", ::getpid(),
                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int Lines(const fs::path& p) {
  const std::string s = ReadAll(p);
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

bool BitEqual(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST_F(EvaluationRecordTest, ValuesReadBackBitForBit) {
  const auto problem = MakeAnalyticProblem("rosenbrock_disk");
  const fs::path path = dir_ / "history.csv";
  // Values with every last bit set, a subnormal, a negative zero, infinity.
  std::vector<Eigen::VectorXd> xs;
  std::vector<PointValues> vs;
  {
    EvaluationRecord record(path, *problem, "f1", false);
    for (int k = 0; k < 4; ++k) {
      Eigen::VectorXd x(2);
      x << std::nextafter(0.1 * k + 1.0 / 3.0, 1.0), -std::nextafter(1.0 / 7.0, 0.0) * k;
      PointValues v = problem->Evaluate(x, k % 2 == 0);
      if (k == 1) v.objective = std::numeric_limits<double>::denorm_min();
      if (k == 2) v.constraints[0] = -0.0;
      if (k == 3) {
        v.ok = false;
        v.objective = std::numeric_limits<double>::infinity();
        v.message = "diverged at step 12, \"quoted\", with a comma";
      }
      record.Append(x, v);
      xs.push_back(x);
      vs.push_back(v);
    }
  }
  EvaluationRecord back(path, *problem, "f1", true);
  ASSERT_EQ(back.size(), 4);
  EXPECT_EQ(back.resumed(), 4);
  EXPECT_FALSE(back.dropped_torn_line());
  for (int k = 0; k < 4; ++k) {
    const EvaluationEntry* e = back.Find(xs[k], false);
    ASSERT_NE(e, nullptr) << k;
    EXPECT_EQ(e->index, k);
    EXPECT_EQ(e->values.ok, vs[k].ok);
    EXPECT_TRUE(BitEqual(e->values.objective, vs[k].objective)) << k;
    EXPECT_TRUE(BitEqual(e->values.constraints[0], vs[k].constraints[0])) << k;
    EXPECT_EQ(e->values.has_gradient, vs[k].has_gradient);
    EXPECT_EQ(e->values.message, vs[k].message);
    if (vs[k].has_gradient) {
      for (int j = 0; j < 2; ++j) {
        EXPECT_TRUE(BitEqual(e->values.objective_gradient[j], vs[k].objective_gradient[j]));
        EXPECT_TRUE(BitEqual(e->values.constraint_jacobian(0, j), vs[k].constraint_jacobian(0, j)));
      }
    }
  }
  // A value-only entry does not answer a request for a gradient.
  EXPECT_EQ(back.Find(xs[1], true), nullptr);
  EXPECT_NE(back.Find(xs[0], true), nullptr);
  // A point one ulp away is another point.
  Eigen::VectorXd near = xs[0];
  near[0] = std::nextafter(near[0], 2.0);
  EXPECT_EQ(back.Find(near, false), nullptr);
}

TEST_F(EvaluationRecordTest, TornLastLineIsDroppedAndForeignRecordsRefused) {
  const auto problem = MakeAnalyticProblem("rosenbrock_disk");
  const fs::path path = dir_ / "history.csv";
  {
    EvaluationRecord record(path, *problem, "f1", false);
    record.Append(problem->initial_point(), problem->Evaluate(problem->initial_point(), true));
  }
  const std::string whole = ReadAll(path);
  { std::ofstream(path, std::ios::app) << "1,1,0,1,0,0,0x1.8p-3,0x1.3"; }
  {
    EvaluationRecord record(path, *problem, "f1", true);
    EXPECT_TRUE(record.dropped_torn_line());
    EXPECT_EQ(record.size(), 1);
  }
  EXPECT_EQ(ReadAll(path), whole);  // truncated back to its whole lines
  // Another study's record, an existing record without resume, none to resume.
  EXPECT_THROW(EvaluationRecord(path, *problem, "other", true), std::invalid_argument);
  EXPECT_THROW(EvaluationRecord(path, *problem, "f1", false), std::invalid_argument);
  EXPECT_THROW(EvaluationRecord(dir_ / "none.csv", *problem, "f1", true), std::invalid_argument);
  const auto other = MakeAnalyticProblem("rosenbrock_4d");
  EXPECT_THROW(EvaluationRecord(path, *other, "f1", true), std::invalid_argument);
}

// Every whole line carries its checksum: a flipped bit anywhere in an entry
// (a digit of a value, the ok flag, the message) is refused naming the
// record and the line, never read as another evaluation; a record of the
// previous format (v1, no checksums) is refused naming its version.
TEST_F(EvaluationRecordTest, CorruptLinesAndOtherVersionsAreRefused) {
  const auto problem = MakeAnalyticProblem("rosenbrock_disk");
  const fs::path path = dir_ / "history.csv";
  {
    EvaluationRecord record(path, *problem, "f1", false);
    for (int k = 0; k < 3; ++k) {
      Eigen::VectorXd x = problem->initial_point();
      x[0] += 0.125 * k;
      record.Append(x, problem->Evaluate(x, k != 1));
    }
  }
  const std::string whole = ReadAll(path);
  const size_t entries_begin = whole.find('\n', whole.find('\n') + 1) + 1;
  int flips = 0, accepted = 0, unnamed = 0;
  for (size_t byte = entries_begin; byte < whole.size(); ++byte) {
    if (whole[byte] == '\n') continue;  // a split line is another test's matter
    for (int bit = 0; bit < 7; ++bit, ++flips) {
      std::string text = whole;
      text[byte] = static_cast<char>(text[byte] ^ (1 << bit));
      if (text[byte] == '\n') continue;
      { std::ofstream(path, std::ios::binary | std::ios::trunc) << text; }
      try {
        EvaluationRecord record(path, *problem, "f1", true);
        ++accepted;
      } catch (const std::invalid_argument& e) {
        unnamed += std::string(e.what()).find(path.string() + "' line ") == std::string::npos;
      }
    }
  }
  EXPECT_GT(flips, 1000);
  EXPECT_EQ(accepted, 0);
  EXPECT_EQ(unnamed, 0);
  std::string v1 = whole;
  v1.replace(v1.find(" v2 "), 4, " v1 ");
  { std::ofstream(path, std::ios::binary | std::ios::trunc) << v1; }
  try {
    EvaluationRecord record(path, *problem, "f1", true);
    FAIL() << "a v1 record was read";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("another format version"), std::string::npos) << e.what();
  }
}

TEST_F(EvaluationRecordTest, CacheAnswersRepeatedPoints) {
  const auto problem = MakeAnalyticProblem("rosenbrock_disk");
  EvaluationRecord record({}, *problem, "f", false);
  CachedEvaluator evaluator(*problem, record);
  const Eigen::VectorXd x = problem->initial_point();
  evaluator.At(x, false);
  evaluator.At(x, false);
  EXPECT_EQ(evaluator.new_evaluations(), 1);
  EXPECT_EQ(evaluator.answered_from_record(), 1);
  evaluator.At(x, true);  // the value-only entry cannot answer a gradient
  evaluator.At(x, false);
  EXPECT_EQ(evaluator.new_evaluations(), 2);
  EXPECT_EQ(evaluator.answered_from_record(), 2);
  EXPECT_EQ(evaluator.forward_runs(), 2);
  EXPECT_EQ(evaluator.adjoint_sweeps(), 1);
}

// The analytic problem, slowed down so that a kill lands mid-run.
class SlowProblem final : public Problem {
 public:
  explicit SlowProblem(std::unique_ptr<Problem> p) : p_(std::move(p)) {}
  std::string name() const override { return p_->name(); }
  const std::vector<DesignVariable>& variables() const override { return p_->variables(); }
  const std::vector<ConstraintSpec>& constraints() const override { return p_->constraints(); }
  std::string objective_name() const override { return p_->objective_name(); }
  std::string objective_unit() const override { return p_->objective_unit(); }
  bool maximize() const override { return p_->maximize(); }
  PointValues Evaluate(const Eigen::VectorXd& x, bool g) const override {
    std::this_thread::sleep_for(std::chrono::milliseconds(15));
    return p_->Evaluate(x, g);
  }

 private:
  std::unique_ptr<Problem> p_;
};

OptimizationSummary Optimize(const Problem& problem, const fs::path& path, bool resume,
                             int* new_evaluations = nullptr) {
  EvaluationRecord record(path, problem, "study", resume);
  CachedEvaluator evaluator(problem, record);
  OptimizerOptions options;
  options.algorithm = "LD_SLSQP";
  options.xtol_rel = 1e-10;
  const OptimizationSummary s = RunNlopt(evaluator, options);
  if (new_evaluations) *new_evaluations = evaluator.new_evaluations();
  return s;
}

TEST_F(EvaluationRecordTest, KilledRunResumesToTheSameOptimumBitForBit) {
  const SlowProblem problem(MakeAnalyticProblem("rosenbrock_disk"));
  int uninterrupted_new = 0;
  const OptimizationSummary reference =
      Optimize(problem, dir_ / "reference.csv", false, &uninterrupted_new);
  ASSERT_TRUE(reference.success) << reference.termination << reference.message;
  const int total_lines = Lines(dir_ / "reference.csv");
  ASSERT_GT(total_lines, 12);

  const fs::path path = dir_ / "killed.csv";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    Optimize(problem, path, false);
    ::_exit(0);
  }
  // Kill it with SIGKILL once it has recorded a few evaluations.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(path) || Lines(path) < 2 + 6) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const int killed_at = Lines(path) - 2;
  fmt::print("killed after {} of {} evaluations\n", killed_at, total_lines - 2);
  ASSERT_LT(killed_at, total_lines - 2);

  int resumed_new = 0;
  const OptimizationSummary resumed = Optimize(problem, path, true, &resumed_new);
  ASSERT_TRUE(resumed.success);
  for (int j = 0; j < 2; ++j) EXPECT_TRUE(BitEqual(resumed.x[j], reference.x[j])) << j;
  EXPECT_TRUE(BitEqual(resumed.objective, reference.objective));
  EXPECT_EQ(resumed.iterations, reference.iterations);
  // No finished evaluation repeated: the two runs together did the
  // uninterrupted run's work.
  EXPECT_EQ(killed_at + resumed_new, uninterrupted_new);
  EXPECT_EQ(Lines(path), total_lines);
}

}  // namespace
}  // namespace rowflow::optimize
