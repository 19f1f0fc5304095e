// Reading of study files (TOML): a table's reader that knows its file and
// dotted prefix, so that every error names the file, the key, the value
// and what is allowed, and that checks that every key present was asked
// for. Shared by the optimization (study_config.h) and sensitivity
// (optimize/sensitivity/sensitivity_study.h) studies.
#pragma once

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "solver/io/config_reader.h"

namespace rowflow::optimize {

// A table's reader that knows its file and dotted prefix, and checks that
// every key present was asked for.
class StudySection {
 public:
  StudySection(std::string file, std::string prefix, const toml::table* t)
      : file_(std::move(file)), prefix_(std::move(prefix)), t_(t) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw io::ConfigError(fmt::format("{}: {}{}: {}", file_, prefix_, key, what));
  }
  const toml::node* Get(const std::string& key) {
    known_.insert(key);
    return t_ ? t_->get(key) : nullptr;
  }
  bool Has(const std::string& key) {
    known_.insert(key);
    return t_ && t_->contains(key);
  }
  std::string String(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& allowed = {}) {
    const toml::node* n = Get(key);
    if (!n) return fallback;
    const auto v = n->value<std::string>();
    if (!v) Fail(key, "expected a string");
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), *v) == allowed.end())
      Fail(key, fmt::format("\"{}\": allowed {}", *v, fmt::join(allowed, ", ")));
    return *v;
  }
  double Double(const std::string& key, double fallback, double lo, double hi) {
    const toml::node* n = Get(key);
    if (!n) return fallback;
    const auto v = n->value<double>();
    if (!v || !n->is_number()) Fail(key, "expected a number");
    if (!(*v >= lo && *v <= hi)) Fail(key, fmt::format("{}: allowed [{}, {}]", *v, lo, hi));
    return *v;
  }
  int Int(const std::string& key, int fallback, int lo, int hi) {
    const toml::node* n = Get(key);
    if (!n) return fallback;
    const auto v = n->value<int64_t>();
    if (!v || !n->is_integer()) Fail(key, "expected an integer");
    if (*v < lo || *v > hi) Fail(key, fmt::format("{}: allowed {} to {}", *v, lo, hi));
    return static_cast<int>(*v);
  }
  bool Bool(const std::string& key, bool fallback) {
    const toml::node* n = Get(key);
    if (!n) return fallback;
    const auto v = n->value<bool>();
    if (!v || !n->is_boolean()) Fail(key, "expected true or false");
    return *v;
  }
  StudySection Table(const std::string& key) {
    const toml::node* n = Get(key);
    if (n && !n->is_table()) Fail(key, "expected a table");
    return StudySection(file_, prefix_ + key + ".", n ? n->as_table() : nullptr);
  }
  void CheckNoUnknownKeys() const {
    if (!t_) return;
    for (const auto& [k, v] : *t_)
      if (!known_.count(std::string(k.str())))
        throw io::ConfigError(fmt::format("{}: unknown key {}{} (known here: {})", file_, prefix_,
                                      k.str(), fmt::join(known_, ", ")));
  }
  const toml::table* table() const { return t_; }
  const std::string& file() const { return file_; }
  const std::string& prefix() const { return prefix_; }

 private:
  std::string file_, prefix_;
  const toml::table* t_;
  std::set<std::string> known_;
};

// The file's text; io::ConfigError naming `what` and the path otherwise.
std::string ReadStudyText(const std::filesystem::path& p, const std::string& what);
// `text` parsed; a syntax error is io::ConfigError "SOURCE:LINE:COLUMN: what".
toml::table ParseStudyToml(const std::string& text, const std::string& source);
// `over` merged into `base`: tables recursively, anything else replaced.
// A table replaced by a value, or a value by a table, is io::ConfigError
// naming the key under `prefix` ("problem.case_overrides.run = 1e308: ...").
void MergeToml(toml::table& base, const toml::table& over, const std::string& prefix);

}  // namespace rowflow::optimize
