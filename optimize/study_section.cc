#include "optimize/study_section.h"

#include <fstream>
#include <sstream>

namespace rowflow::optimize {

std::string ReadStudyText(const std::filesystem::path& p, const std::string& what) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw io::ConfigError(fmt::format("{} '{}' cannot be read", what, p.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

toml::table ParseStudyToml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw io::ConfigError(
        fmt::format("{}:{}:{}: {}", source, e.source().begin.line, e.source().begin.column, e.description()));
  }
}

void MergeToml(toml::table& base, const toml::table& over, const std::string& prefix) {
  for (const auto& [k, v] : over) {
    const std::string key = prefix + "." + std::string(k.str());
    const toml::node* old = base.get(k.str());
    if (old && old->is_table() != v.is_table()) {
      std::ostringstream value;
      v.visit([&](const auto& n) { value << n; });
      throw io::ConfigError(fmt::format("{} = {}: the case's '{}' is {}, so the override must be {}", key,
                                        value.str(), k.str(), old->is_table() ? "a table" : "a value",
                                        old->is_table() ? "a table of its keys" : "a value"));
    }
    if (old && v.is_table())
      MergeToml(*base[k].as_table(), *v.as_table(), key);
    else
      base.insert_or_assign(k, v);
  }
}

}  // namespace rowflow::optimize
