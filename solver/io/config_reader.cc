#include "solver/io/config_reader.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

namespace rowflow::io {

namespace {

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", \"" : "\"") + v[i] + "\"";
  return s;
}

std::string Describe(const toml::node& n) {
  std::ostringstream os;
  n.visit([&os](const auto& v) { os << v; });
  return os.str();
}

}  // namespace

ConfigTable::ConfigTable(std::shared_ptr<Shared> shared, const toml::table* table,
                         std::string prefix)
    : shared_(std::move(shared)), table_(table), prefix_(std::move(prefix)) {}

ConfigTable ConfigTable::FromString(const std::string& text, const std::string& source_name) {
  auto shared = std::make_shared<Shared>();
  shared->source = source_name;
  try {
    shared->root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: {}", source_name, e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  const toml::table* root = &shared->root;
  return ConfigTable(shared, root, "");
}

ConfigTable ConfigTable::FromFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(fmt::format("cannot read case file '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return FromString(ss.str(), path);
}

std::string ConfigTable::Path(const std::string& key) const { return prefix_ + key; }

void ConfigTable::Fail(const std::string& message) const {
  throw ConfigError(fmt::format("{}: {}", shared_->source, message));
}

const toml::node* ConfigTable::Node(const std::string& key) {
  shared_->asked.insert(Path(key));
  if (!table_) return nullptr;
  return table_->get(key);
}

bool ConfigTable::Has(const std::string& key) const {
  shared_->asked.insert(Path(key));
  return table_ && table_->contains(key);
}

double ConfigTable::GetDouble(const std::string& key, double fallback, double lo, double hi) {
  const toml::node* n = Node(key);
  if (!n) return fallback;
  std::optional<double> v = n->value<double>();
  if (!v || !n->is_number())
    Fail(fmt::format("{} = {} must be a number in [{}, {}]", Path(key), Describe(*n), lo, hi));
  if (!(std::isfinite(*v) && *v >= lo && *v <= hi))
    Fail(fmt::format("{} = {} is out of range [{}, {}]", Path(key), *v, lo, hi));
  return *v;
}

double ConfigTable::RequireDouble(const std::string& key, double lo, double hi) {
  if (!Has(key)) {
    Node(key);
    Fail(fmt::format("{} is required (a number in [{}, {}])", Path(key), lo, hi));
  }
  return GetDouble(key, 0.0, lo, hi);
}

int ConfigTable::GetInt(const std::string& key, int fallback, int lo, int hi) {
  const toml::node* n = Node(key);
  if (!n) return fallback;
  if (!n->is_integer())
    Fail(fmt::format("{} = {} must be an integer in [{}, {}]", Path(key), Describe(*n), lo, hi));
  const int64_t v = *n->value<int64_t>();
  if (v < lo || v > hi) Fail(fmt::format("{} = {} is out of range [{}, {}]", Path(key), v, lo, hi));
  return static_cast<int>(v);
}

bool ConfigTable::GetBool(const std::string& key, bool fallback) {
  const toml::node* n = Node(key);
  if (!n) return fallback;
  if (!n->is_boolean())
    Fail(fmt::format("{} = {} must be true or false", Path(key), Describe(*n)));
  return *n->value<bool>();
}

std::string ConfigTable::GetString(const std::string& key, const std::string& fallback,
                                   const std::vector<std::string>& allowed) {
  const toml::node* n = Node(key);
  if (!n) return fallback;
  if (!n->is_string())
    Fail(fmt::format("{} = {} must be a string{}", Path(key), Describe(*n),
                     allowed.empty() ? "" : " (one of " + Join(allowed) + ")"));
  std::string v = *n->value<std::string>();
  if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end())
    Fail(fmt::format("{} = \"{}\" is not one of {}", Path(key), v, Join(allowed)));
  return v;
}

std::string ConfigTable::RequireString(const std::string& key,
                                       const std::vector<std::string>& allowed) {
  if (!Has(key)) {
    Node(key);
    Fail(fmt::format("{} is required{}", Path(key),
                     allowed.empty() ? "" : " (one of " + Join(allowed) + ")"));
  }
  return GetString(key, "", allowed);
}

std::vector<std::array<double, 2>> ConfigTable::GetPoints(const std::string& key) {
  std::vector<std::array<double, 2>> out;
  const toml::node* n = Node(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) Fail(fmt::format("{} = {} must be an array of [x_m, y_m] pairs", Path(key), Describe(*n)));
  for (size_t i = 0; i < a->size(); ++i) {
    const toml::array* p = (*a)[i].as_array();
    if (!p || p->size() != 2 || !(*p)[0].is_number() || !(*p)[1].is_number())
      Fail(fmt::format("{}[{}] = {} must be a pair [x_m, y_m]", Path(key), i, Describe((*a)[i])));
    const double x = *(*p)[0].value<double>(), y = *(*p)[1].value<double>();
    if (!std::isfinite(x) || !std::isfinite(y))
      Fail(fmt::format("{}[{}] = {} must be finite", Path(key), i, Describe((*a)[i])));
    out.push_back({x, y});
  }
  return out;
}

std::vector<double> ConfigTable::GetDoubles(const std::string& key,
                                            const std::vector<double>& fallback, double lo,
                                            double hi) {
  const toml::node* n = Node(key);
  if (!n) return fallback;
  const toml::array* a = n->as_array();
  if (!a) Fail(fmt::format("{} = {} must be an array of numbers", Path(key), Describe(*n)));
  std::vector<double> out;
  for (size_t i = 0; i < a->size(); ++i) {
    const auto v = (*a)[i].value<double>();
    if (!(*a)[i].is_number() || !v)
      Fail(fmt::format("{}[{}] = {} must be a number", Path(key), i, Describe((*a)[i])));
    if (!(*v >= lo && *v <= hi))
      Fail(fmt::format("{}[{}] = {} is out of range [{}, {}]", Path(key), i, *v, lo, hi));
    out.push_back(*v);
  }
  return out;
}

std::vector<std::string> ConfigTable::GetStrings(const std::string& key,
                                                 const std::vector<std::string>& fallback,
                                                 const std::vector<std::string>& allowed) {
  const toml::node* n = Node(key);
  if (!n) return fallback;
  const toml::array* a = n->as_array();
  if (!a) Fail(fmt::format("{} = {} must be an array of strings", Path(key), Describe(*n)));
  std::vector<std::string> out;
  for (size_t i = 0; i < a->size(); ++i) {
    const auto v = (*a)[i].value<std::string>();
    if (!v) Fail(fmt::format("{}[{}] = {} must be a string", Path(key), i, Describe((*a)[i])));
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), *v) == allowed.end())
      Fail(fmt::format("{}[{}] = \"{}\" is not one of {}", Path(key), i, *v,
                       fmt::join(allowed, ", ")));
    out.push_back(*v);
  }
  return out;
}

ConfigTable ConfigTable::Table(const std::string& key) {
  const toml::node* n = Node(key);
  if (!n) return ConfigTable(shared_, nullptr, Path(key) + ".");
  if (!n->is_table()) Fail(fmt::format("{} must be a table ([{}])", Path(key), Path(key)));
  return ConfigTable(shared_, n->as_table(), Path(key) + ".");
}

void ConfigTable::CheckNoUnknownKeys() const {
  std::vector<std::string> problems;
  std::function<void(const toml::table&, const std::string&)> walk =
      [&](const toml::table& t, const std::string& prefix) {
        for (const auto& [k, v] : t) {
          const std::string path = prefix + std::string(k.str());
          if (!shared_->asked.count(path)) {
            std::vector<std::string> known;
            for (const auto& a : shared_->asked)
              if (a.rfind(prefix, 0) == 0 && a.find('.', prefix.size()) == std::string::npos)
                known.push_back(a.substr(prefix.size()));
            problems.push_back(fmt::format("unknown key '{}' (known keys{}: {})", path,
                                           prefix.empty() ? "" : " in [" + prefix.substr(0, prefix.size() - 1) + "]",
                                           Join(known)));
            continue;
          }
          if (const toml::table* sub = v.as_table()) walk(*sub, path + ".");
        }
      };
  walk(shared_->root, "");
  if (!problems.empty()) {
    std::string msg = problems[0];
    for (size_t i = 1; i < problems.size(); ++i) msg += "; " + problems[i];
    Fail(msg);
  }
}

}  // namespace rowflow::io
