// Typed, range-checked reading of TOML case files (toml++), that records
// every key it is asked for so that unknown keys can be reported with the
// known ones. All errors are ConfigError with a message naming the dotted
// key, the value found and the allowed range.
#pragma once

#include <array>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace rowflow::io {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws ConfigError "<source>: <message>" when an Options struct's
// IsValid(std::string*) fails.
template <typename Options>
void CheckOptions(const Options& options, const std::string& source) {
  std::string error;
  if (!options.IsValid(&error)) throw ConfigError(source + ": " + error);
}

class ConfigTable {
 public:
  // Parses a file; throws ConfigError with the file, line and column on a
  // syntax error.
  static ConfigTable FromFile(const std::string& path);
  static ConfigTable FromString(const std::string& text, const std::string& source_name);

  // Optional values with defaults, checked against [lo, hi].
  double GetDouble(const std::string& key, double fallback, double lo, double hi);
  int GetInt(const std::string& key, int fallback, int lo, int hi);
  bool GetBool(const std::string& key, bool fallback);
  std::string GetString(const std::string& key, const std::string& fallback,
                        const std::vector<std::string>& allowed = {});
  // Required values.
  double RequireDouble(const std::string& key, double lo, double hi);
  std::string RequireString(const std::string& key, const std::vector<std::string>& allowed = {});
  // An array of [x, y] pairs (metres), e.g. probes = [[0, 1], [2, 3]].
  std::vector<std::array<double, 2>> GetPoints(const std::string& key);
  // Arrays of numbers or strings; absent: the fallback. Every element is
  // checked (the message names the index).
  std::vector<double> GetDoubles(const std::string& key, const std::vector<double>& fallback,
                                 double lo, double hi);
  std::vector<std::string> GetStrings(const std::string& key,
                                      const std::vector<std::string>& fallback,
                                      const std::vector<std::string>& allowed = {});
  bool Has(const std::string& key) const;
  // A sub-table ([flow] or flow = {...}); an empty table when absent.
  ConfigTable Table(const std::string& key);

  // Throws ConfigError listing every key present in the file that no Get*
  // call asked for, with the keys known in its table.
  void CheckNoUnknownKeys() const;
  const std::string& source() const { return shared_->source; }

 private:
  struct Shared {
    std::string source;
    toml::table root;
    std::set<std::string> asked;  // dotted paths asked for (present or not)
  };
  ConfigTable(std::shared_ptr<Shared> shared, const toml::table* table, std::string prefix);
  std::string Path(const std::string& key) const;
  const toml::node* Node(const std::string& key);
  [[noreturn]] void Fail(const std::string& message) const;

  std::shared_ptr<Shared> shared_;
  const toml::table* table_;  // null for an absent sub-table
  std::string prefix_;        // "" at the root, "flow." below
};

}  // namespace rowflow::io
