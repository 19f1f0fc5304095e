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

void MergeToml(toml::table& base, const toml::table& over) {
  for (const auto& [k, v] : over) {
    if (v.is_table() && base.contains(k) && base[k].is_table())
      MergeToml(*base[k].as_table(), *v.as_table());
    else
      base.insert_or_assign(k, v);
  }
}

}  // namespace rowflow::optimize
