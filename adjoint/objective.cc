#include "adjoint/objective.h"

#include <fmt/format.h>

#include <cctype>
#include <stdexcept>

namespace rowflow::adjoint {

Objective Objective::Parse(const std::string& text) {
  Objective o;
  o.text_ = text;
  size_t i = 0;
  auto skip = [&] {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
  };
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument(
        fmt::format("objective '{}': {} at position {}", text, what, i + 1));
  };
  skip();
  if (i == text.size()) fail("empty objective");
  while (i < text.size()) {
    double sign = 1;
    if (!o.terms_.empty()) {
      if (text[i] != '+' && text[i] != '-') fail("expected + or -");
      sign = text[i] == '-' ? -1 : 1;
      ++i;
      skip();
    } else if (text[i] == '-' || text[i] == '+') {
      sign = text[i] == '-' ? -1 : 1;
      ++i;
      skip();
    }
    double weight = 1;
    if (i < text.size() && (std::isdigit(static_cast<unsigned char>(text[i])) || text[i] == '.')) {
      size_t used = 0;
      try {
        weight = std::stod(text.substr(i), &used);
      } catch (const std::exception&) {
        fail("expected a number");
      }
      i += used;
      skip();
      if (i >= text.size() || text[i] != '*') fail("expected * after the weight");
      ++i;
      skip();
    }
    const size_t start = i;
    while (i < text.size() && (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '_'))
      ++i;
    if (i == start) fail("expected an output name");
    o.terms_.emplace_back(sign * weight, text.substr(start, i - start));
    skip();
  }
  return o;
}

double Objective::Evaluate(const std::map<std::string, double>& outputs) const {
  double j = 0;
  for (const auto& [w, name] : terms_) {
    const auto it = outputs.find(name);
    if (it == outputs.end()) {
      std::string known;
      for (const auto& [k, v] : outputs) known += (known.empty() ? "" : ", ") + k;
      throw std::invalid_argument(
          fmt::format("objective '{}': the case has no output '{}'; it has: {}", text_, name, known));
    }
    j += w * it->second;
  }
  return j;
}

std::string OutputUnit(const std::string& n) {
  auto ends = [&](const char* s) {
    const std::string suffix(s);
    return n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (n.find("_W_rower_") != std::string::npos) return "W";
  if (ends("_m_s")) return "m/s";
  if (ends("_J_m")) return "J/m";
  if (ends("_m2")) return "m^2";
  if (ends("_deg")) return "deg";
  if (ends("_N")) return "N";
  if (ends("_W")) return "W";
  if (ends("_J")) return "J";
  if (ends("_m")) return "m";
  return "1";
}

std::string Objective::unit() const {
  if (terms_.size() == 1) return OutputUnit(terms_.front().second);
  const std::string first = OutputUnit(terms_.front().second);
  for (const auto& t : terms_)
    if (OutputUnit(t.second) != first) return "1";
  return first;
}

}  // namespace rowflow::adjoint
