#include "solver/io/config_reader.h"

#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace rowflow::io {
namespace {

// The message of the ConfigError thrown by f (a test failure if none is).
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError";
  return "";
}

::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

ConfigTable Parse(const std::string& text) { return ConfigTable::FromString(text, "case.toml"); }

TEST(ConfigTable, AbsentKeysGiveTheFallbacks) {
  ConfigTable t = Parse("");
  EXPECT_EQ(t.GetDouble("x_m", 2.5, 0.0, 10.0), 2.5);
  EXPECT_EQ(t.GetInt("n", 7, 1, 10), 7);
  EXPECT_TRUE(t.GetBool("on", true));
  EXPECT_FALSE(t.GetBool("off", false));
  EXPECT_EQ(t.GetString("kind", "wall", {"wall", "open"}), "wall");
  EXPECT_TRUE(t.GetPoints("probes_m").empty());
  EXPECT_FALSE(t.Has("x_m"));
  // An absent sub-table behaves as an empty one.
  ConfigTable flow = t.Table("flow");
  EXPECT_EQ(flow.GetDouble("theta", 0.55, 0.5, 1.0), 0.55);
  EXPECT_EQ(flow.GetInt("num_layers", 1, 1, 200), 1);
  EXPECT_FALSE(flow.Has("theta"));
  // Keys asked for but absent are not unknown keys.
  EXPECT_NO_THROW(t.CheckNoUnknownKeys());
  EXPECT_EQ(t.source(), "case.toml");
}

TEST(ConfigTable, PresentValuesAreRead) {
  ConfigTable t = Parse(R"(
x_m = -3.25
whole = 4          # an integer is accepted where a number is expected
n = 12
on = false
kind = "open"
name = "anything goes"
)");
  EXPECT_EQ(t.GetDouble("x_m", 0.0, -10.0, 10.0), -3.25);
  EXPECT_EQ(t.GetDouble("whole", 0.0, 0.0, 10.0), 4.0);
  EXPECT_EQ(t.GetInt("n", 0, 1, 12), 12);
  EXPECT_FALSE(t.GetBool("on", true));
  EXPECT_EQ(t.GetString("kind", "wall", {"wall", "open"}), "open");
  EXPECT_EQ(t.GetString("name", ""), "anything goes");
  EXPECT_TRUE(t.Has("x_m"));
  EXPECT_NO_THROW(t.CheckNoUnknownKeys());
}

TEST(ConfigTable, DoubleRangeIsInclusiveAndErrorsNameKeyValueAndRange) {
  ConfigTable t = Parse("[flow]\nlo = 0.5\nhi = 1.0\ntheta = 1.5\nlow = 0.25\n");
  ConfigTable flow = t.Table("flow");
  EXPECT_EQ(flow.GetDouble("lo", 0.55, 0.5, 1.0), 0.5);
  EXPECT_EQ(flow.GetDouble("hi", 0.55, 0.5, 1.0), 1.0);
  EXPECT_EQ(ErrorOf([&] { flow.GetDouble("theta", 0.55, 0.5, 1.0); }),
            "case.toml: flow.theta = 1.5 is out of range [0.5, 1]");
  EXPECT_EQ(ErrorOf([&] { flow.GetDouble("low", 0.55, 0.5, 1.0); }),
            "case.toml: flow.low = 0.25 is out of range [0.5, 1]");
}

TEST(ConfigTable, NonFiniteDoublesAreOutOfRange) {
  ConfigTable t = Parse("a = nan\nb = inf\nc = -inf\n");
  EXPECT_EQ(ErrorOf([&] { t.GetDouble("a", 0.0, -1e300, 1e300); }),
            "case.toml: a = nan is out of range [-1e+300, 1e+300]");
  EXPECT_EQ(ErrorOf([&] { t.GetDouble("b", 0.0, -1e300, 1e300); }),
            "case.toml: b = inf is out of range [-1e+300, 1e+300]");
  EXPECT_EQ(ErrorOf([&] { t.GetDouble("c", 0.0, -1e300, 1e300); }),
            "case.toml: c = -inf is out of range [-1e+300, 1e+300]");
}

TEST(ConfigTable, DoubleOfTheWrongTypeMustBeANumber) {
  ConfigTable t = Parse("[flow]\ntheta = \"high\"\nflag = true\nlist = [1, 2]\n");
  ConfigTable flow = t.Table("flow");
  // The value found is echoed as toml++ prints it: strings as TOML literal
  // strings, in single quotes.
  EXPECT_EQ(ErrorOf([&] { flow.GetDouble("theta", 0.55, 0.5, 1.0); }),
            "case.toml: flow.theta = 'high' must be a number in [0.5, 1]");
  const std::string b = ErrorOf([&] { flow.GetDouble("flag", 0.55, 0.5, 1.0); });
  EXPECT_EQ(b, "case.toml: flow.flag = true must be a number in [0.5, 1]");
  const std::string l = ErrorOf([&] { flow.GetDouble("list", 0.55, 0.5, 1.0); });
  EXPECT_TRUE(Contains(l, "case.toml: flow.list = ")) << l;
  EXPECT_TRUE(Contains(l, "must be a number in [0.5, 1]")) << l;
  // RequireDouble reports a present value of the wrong type the same way.
  EXPECT_EQ(ErrorOf([&] { flow.RequireDouble("theta", 0.5, 1.0); }),
            "case.toml: flow.theta = 'high' must be a number in [0.5, 1]");
}

TEST(ConfigTable, IntRequiresAnIntegerInRange) {
  ConfigTable t = Parse(R"(
[flow]
half = 2.5
whole_float = 2.0
zero = 0
big = 1000000000000
text = "two"
ok = 200
)");
  ConfigTable flow = t.Table("flow");
  EXPECT_EQ(flow.GetInt("ok", 1, 1, 200), 200);
  EXPECT_EQ(ErrorOf([&] { flow.GetInt("half", 1, 1, 200); }),
            "case.toml: flow.half = 2.5 must be an integer in [1, 200]");
  // 2.0 is a TOML float, not an integer.
  EXPECT_EQ(ErrorOf([&] { flow.GetInt("whole_float", 1, 1, 200); }),
            "case.toml: flow.whole_float = 2.0 must be an integer in [1, 200]");
  EXPECT_EQ(ErrorOf([&] { flow.GetInt("zero", 1, 1, 200); }),
            "case.toml: flow.zero = 0 is out of range [1, 200]");
  // Beyond the range of int: no wrap-around.
  EXPECT_EQ(ErrorOf([&] { flow.GetInt("big", 1, 1, 200); }),
            "case.toml: flow.big = 1000000000000 is out of range [1, 200]");
  EXPECT_EQ(ErrorOf([&] { flow.GetInt("text", 1, 1, 200); }),
            "case.toml: flow.text = 'two' must be an integer in [1, 200]");
}

TEST(ConfigTable, BoolMustBeTrueOrFalse) {
  ConfigTable t = Parse("[hull]\none = 1\nyes = \"yes\"\n");
  ConfigTable hull = t.Table("hull");
  EXPECT_EQ(ErrorOf([&] { hull.GetBool("one", true); }),
            "case.toml: hull.one = 1 must be true or false");
  EXPECT_EQ(ErrorOf([&] { hull.GetBool("yes", true); }),
            "case.toml: hull.yes = 'yes' must be true or false");
}

TEST(ConfigTable, StringErrorsListTheAllowedStrings) {
  ConfigTable t = Parse("name = 3\n[contact]\nsolver = \"newton\"\nnumber = 3\n");
  ConfigTable contact = t.Table("contact");
  EXPECT_EQ(ErrorOf([&] { contact.GetString("solver", "active_set", {"active_set", "uzawa"}); }),
            "case.toml: contact.solver = \"newton\" is not one of \"active_set\", \"uzawa\"");
  EXPECT_EQ(ErrorOf([&] { contact.GetString("number", "active_set", {"active_set", "uzawa"}); }),
            "case.toml: contact.number = 3 must be a string (one of \"active_set\", \"uzawa\")");
  EXPECT_EQ(ErrorOf([&] { t.GetString("name", "case"); }), "case.toml: name = 3 must be a string");
  EXPECT_EQ(ErrorOf([&] { contact.RequireString("solver", {"active_set", "uzawa"}); }),
            "case.toml: contact.solver = \"newton\" is not one of \"active_set\", \"uzawa\"");
}

TEST(ConfigTable, RequiredKeysThatAreMissingAreNamedWithTheirRange) {
  ConfigTable t = Parse("[time]\nend_time_s = 2.0\n");
  ConfigTable time = t.Table("time");
  EXPECT_EQ(time.RequireDouble("end_time_s", 0.0, 1e7), 2.0);
  EXPECT_EQ(ErrorOf([&] { time.RequireDouble("dt_s", 0.5, 100.0); }),
            "case.toml: time.dt_s is required (a number in [0.5, 100])");
  // Also when the whole table is missing.
  ConfigTable mesh = t.Table("mesh");
  EXPECT_EQ(ErrorOf([&] { mesh.RequireDouble("spacing_m", 0.001, 10.0); }),
            "case.toml: mesh.spacing_m is required (a number in [0.001, 10])");
  EXPECT_EQ(ErrorOf([&] { mesh.RequireString("file"); }), "case.toml: mesh.file is required");
  EXPECT_EQ(ErrorOf([&] { mesh.RequireString("source", {"rectangle", "gmsh"}); }),
            "case.toml: mesh.source is required (one of \"rectangle\", \"gmsh\")");
  // A present required value is still range-checked.
  ConfigTable t2 = Parse("[time]\ndt_s = 200\n");
  EXPECT_EQ(ErrorOf([&] { t2.Table("time").RequireDouble("dt_s", 0.5, 100.0); }),
            "case.toml: time.dt_s = 200 is out of range [0.5, 100]");
  // A required key that was asked for is known, so the check passes.
  EXPECT_NO_THROW(t.CheckNoUnknownKeys());
}

TEST(ConfigTable, PointsAreParsed) {
  ConfigTable t = Parse("[output]\nprobes_m = [[0, 1], [2.5, -3.0], [-1e3, 4]]\nnone = []\n");
  ConfigTable out = t.Table("output");
  const std::vector<std::array<double, 2>> p = out.GetPoints("probes_m");
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[0][0], 0.0);
  EXPECT_EQ(p[0][1], 1.0);
  EXPECT_EQ(p[1][0], 2.5);
  EXPECT_EQ(p[1][1], -3.0);
  EXPECT_EQ(p[2][0], -1000.0);
  EXPECT_EQ(p[2][1], 4.0);
  EXPECT_TRUE(out.GetPoints("none").empty());
  EXPECT_NO_THROW(t.CheckNoUnknownKeys());
}

TEST(ConfigTable, BadPointsNameTheElement) {
  ConfigTable t = Parse(R"(
[output]
short = [[0, 1], [2]]
long = [[0, 1, 2]]
scalar = [[0, 1], 5]
text = [[0, "a"]]
flat = 3
)");
  ConfigTable out = t.Table("output");
  EXPECT_EQ(ErrorOf([&] { out.GetPoints("short"); }),
            "case.toml: output.short[1] = [ 2 ] must be a pair [x_m, y_m]");
  const std::string l = ErrorOf([&] { out.GetPoints("long"); });
  EXPECT_TRUE(Contains(l, "case.toml: output.long[0] = ")) << l;
  EXPECT_TRUE(Contains(l, "must be a pair [x_m, y_m]")) << l;
  EXPECT_EQ(ErrorOf([&] { out.GetPoints("scalar"); }),
            "case.toml: output.scalar[1] = 5 must be a pair [x_m, y_m]");
  const std::string s = ErrorOf([&] { out.GetPoints("text"); });
  EXPECT_TRUE(Contains(s, "case.toml: output.text[0] = ")) << s;
  EXPECT_TRUE(Contains(s, "must be a pair [x_m, y_m]")) << s;
  EXPECT_EQ(ErrorOf([&] { out.GetPoints("flat"); }),
            "case.toml: output.flat = 3 must be an array of [x_m, y_m] pairs");
}

TEST(ConfigTable, NestedTablesGiveDottedPaths) {
  const char* forms[] = {
      "[output.wake_angle]\nlines = 1\n",
      "[output]\nwake_angle = { lines = 1 }\n",
      "output = { wake_angle = { lines = 1 } }\n",
  };
  for (const char* text : forms) {
    SCOPED_TRACE(text);
    ConfigTable t = Parse(text);
    ConfigTable wake = t.Table("output").Table("wake_angle");
    EXPECT_TRUE(wake.Has("lines"));
    EXPECT_EQ(ErrorOf([&] { wake.GetInt("lines", 9, 2, 1000); }),
              "case.toml: output.wake_angle.lines = 1 is out of range [2, 1000]");
  }
  // Absent nested tables still carry their path.
  ConfigTable t = Parse("");
  EXPECT_EQ(ErrorOf([&] { t.Table("a").Table("b").RequireDouble("c", 0.0, 1.0); }),
            "case.toml: a.b.c is required (a number in [0, 1])");
}

TEST(ConfigTable, TableOfANonTableIsAnError) {
  ConfigTable t = Parse("flow = 3\n[output]\nwake_angle = true\n");
  EXPECT_EQ(ErrorOf([&] { t.Table("flow"); }), "case.toml: flow must be a table ([flow])");
  ConfigTable out = t.Table("output");
  EXPECT_EQ(ErrorOf([&] { out.Table("wake_angle"); }),
            "case.toml: output.wake_angle must be a table ([output.wake_angle])");
}

TEST(ConfigTable, UnknownNestedKeyIsReportedWithItsDottedPathAndTheKnownKeys) {
  ConfigTable t = Parse("[flow]\ntheta = 0.6\nthetta = 0.7\n");
  ConfigTable flow = t.Table("flow");
  flow.GetDouble("theta", 0.55, 0.5, 1.0);
  flow.GetInt("num_layers", 1, 1, 200);  // known although absent
  EXPECT_EQ(ErrorOf([&] { t.CheckNoUnknownKeys(); }),
            "case.toml: unknown key 'flow.thetta' (known keys in [flow]: \"num_layers\", "
            "\"theta\")");
}

TEST(ConfigTable, UnknownTopLevelKeyListsTheTopLevelKnownKeys) {
  ConfigTable t = Parse("nmae = \"x\"\n[flow]\ntheta = 0.6\n");
  t.GetString("name", "case");
  t.Table("flow").GetDouble("theta", 0.55, 0.5, 1.0);
  // Only the keys of the root table are listed, not flow.theta.
  EXPECT_EQ(ErrorOf([&] { t.CheckNoUnknownKeys(); }),
            "case.toml: unknown key 'nmae' (known keys: \"flow\", \"name\")");
}

TEST(ConfigTable, UnknownKeysInDeeperTablesAndUnaskedTables) {
  ConfigTable t = Parse(R"(
[output]
fields_interval_s = 1.0
[output.wake_angle]
enabld = true
[flwo]
theta = 0.6
)");
  ConfigTable out = t.Table("output");
  out.GetDouble("fields_interval_s", 0.0, 0.0, 1e7);
  ConfigTable wake = out.Table("wake_angle");
  wake.GetBool("enabled", false);
  wake.GetInt("lines", 9, 2, 1000);
  const std::string e = ErrorOf([&] { t.CheckNoUnknownKeys(); });
  // Every unknown key is reported; an unasked table once, not its contents.
  EXPECT_TRUE(Contains(e, "unknown key 'flwo' (known keys: \"output\")")) << e;
  EXPECT_TRUE(Contains(e, "unknown key 'output.wake_angle.enabld' (known keys in "
                          "[output.wake_angle]: \"enabled\", \"lines\")"))
      << e;
  EXPECT_FALSE(Contains(e, "flwo.theta")) << e;
  EXPECT_TRUE(Contains(e, "; ")) << e;
  EXPECT_EQ(e.rfind("case.toml: ", 0), 0u) << e;
}

TEST(ConfigTable, AllKeysAskedPassesTheCheck) {
  ConfigTable t = Parse("name = \"n\"\n[flow]\ntheta = 0.6\n[output.wake_angle]\nlines = 3\n");
  t.GetString("name", "case");
  t.Table("flow").GetDouble("theta", 0.55, 0.5, 1.0);
  t.Table("output").Table("wake_angle").GetInt("lines", 9, 2, 1000);
  EXPECT_NO_THROW(t.CheckNoUnknownKeys());
}

TEST(ConfigTable, SyntaxErrorNamesSourceLineAndColumn) {
  const std::string e = ErrorOf([] { Parse("name = \"x\"\n[flow]\ntheta = = 0.6\n"); });
  EXPECT_EQ(e.rfind("case.toml:3:", 0), 0u) << e;
  // An unterminated table header on line 2.
  const std::string h = ErrorOf([] { Parse("a = 1\n[flow\nb = 2\n"); });
  EXPECT_EQ(h.rfind("case.toml:2:", 0), 0u) << h;
  // A duplicated key on line 3.
  const std::string d = ErrorOf([] { Parse("a = 1\nb = 2\na = 3\n"); });
  EXPECT_EQ(d.rfind("case.toml:3:", 0), 0u) << d;
}

TEST(ConfigTable, FromFileReadsAndNamesThePath) {
  const std::string path = ::testing::TempDir() + "config_reader_test_case.toml";
  {
    std::ofstream f(path);
    f << "[flow]\ntheta = 1.5\n";
  }
  ConfigTable t = ConfigTable::FromFile(path);
  EXPECT_EQ(t.source(), path);
  EXPECT_EQ(ErrorOf([&] { t.Table("flow").GetDouble("theta", 0.55, 0.5, 1.0); }),
            path + ": flow.theta = 1.5 is out of range [0.5, 1]");
  {
    std::ofstream f(path);
    f << "# comment\n\nx = \n";
  }
  const std::string e = ErrorOf([&] { ConfigTable::FromFile(path); });
  EXPECT_EQ(e.rfind(path + ":3:", 0), 0u) << e;
  std::filesystem::remove(path);
  const std::string missing = ::testing::TempDir() + "config_reader_test_missing.toml";
  EXPECT_EQ(ErrorOf([&] { ConfigTable::FromFile(missing); }),
            "cannot read case file '" + missing + "'");
}

}  // namespace
}  // namespace rowflow::io
