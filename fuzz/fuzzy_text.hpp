#pragma once
// Minimal readers of the two text formats controller/export.hpp writes, for the export fuzz
// target: enough of fuzzylite's FLL and MATLAB's FIS to get the ranges, the sets and the rules
// back, refusing anything that is not well formed (a number that does not parse or is not
// finite, a set whose corners are out of order, a missing section). They are deliberately
// independent of the exporter's code so that they check its text, not restate it.
#include <array>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace pneuforce::fuzz {

struct TextSet {
  std::string name;
  double a = 0.0, b = 0.0, c = 0.0;  // triangle left, peak, right
};

struct TextVariable {
  std::string name;
  double lo = 0.0, hi = 0.0;
  std::vector<TextSet> sets;
};

struct TextSystem {
  std::string name;
  TextVariable input, output;
  std::vector<std::pair<int, int>> rules;  // input set -> output set (indices)
};

// A finite number spelled completely by `text`.
inline std::optional<double> finite_number(const std::string& text) {
  if (text.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

inline bool well_ordered(const TextVariable& v) {
  if (!(v.lo < v.hi) || v.sets.empty()) return false;
  for (const TextSet& s : v.sets)
    if (!(s.a <= s.b && s.b <= s.c && s.a >= v.lo && s.c <= v.hi)) return false;
  return true;
}

inline int set_index(const TextVariable& v, const std::string& name) {
  for (std::size_t i = 0; i < v.sets.size(); ++i)
    if (v.sets[i].name == name) return static_cast<int>(i);
  return -1;
}

// fuzzylite FLL: "Engine:", "InputVariable:", "OutputVariable:", "RuleBlock:" sections with
// indented "key: value" lines; terms "term: NAME Triangle A B C"; rules "rule: if IN is X then OUT is Y".
inline std::optional<TextSystem> read_fll(const std::string& text) {
  TextSystem sys;
  std::istringstream in(text);
  std::string line;
  TextVariable* current = nullptr;
  bool have_in = false, have_out = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "Engine:") {
      words >> sys.name;
    } else if (key == "InputVariable:") {
      current = &sys.input;
      have_in = true;
      words >> current->name;
    } else if (key == "OutputVariable:") {
      current = &sys.output;
      have_out = true;
      words >> current->name;
    } else if (key == "RuleBlock:") {
      current = nullptr;
    } else if (key == "range:") {
      std::string lo, hi;
      words >> lo >> hi;
      const auto l = finite_number(lo), h = finite_number(hi);
      if (!current || !l || !h) return std::nullopt;
      current->lo = *l;
      current->hi = *h;
    } else if (key == "term:") {
      std::string name, shape, a, b, c;
      words >> name >> shape >> a >> b >> c;
      const auto x = finite_number(a), y = finite_number(b), z = finite_number(c);
      if (!current || shape != "Triangle" || !x || !y || !z) return std::nullopt;
      current->sets.push_back({name, *x, *y, *z});
    } else if (key == "rule:") {
      std::string if_, in_name, is1, in_set, then_, out_name, is2, out_set;
      words >> if_ >> in_name >> is1 >> in_set >> then_ >> out_name >> is2 >> out_set;
      if (if_ != "if" || is1 != "is" || then_ != "then" || is2 != "is" || in_name != sys.input.name ||
          out_name != sys.output.name)
        return std::nullopt;
      const int i = set_index(sys.input, in_set), o = set_index(sys.output, out_set);
      if (i < 0 || o < 0) return std::nullopt;
      sys.rules.emplace_back(i, o);
    } else if (key == "default:") {
      std::string v;
      words >> v;
      if (!finite_number(v)) return std::nullopt;
    }
  }
  if (!have_in || !have_out || sys.rules.empty() || !well_ordered(sys.input) || !well_ordered(sys.output))
    return std::nullopt;
  return sys;
}

// MATLAB FIS: [System], [Input1], [Output1], [Rules]; "Range=[lo hi]",
// "MFk='Name':'trimf',[a b c]", rules "i, o (1) : 1".
inline std::optional<TextSystem> read_fis(const std::string& text) {
  TextSystem sys;
  std::istringstream in(text);
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line.front() == '[' && line.back() == ']') {
      section = line;
      continue;
    }
    TextVariable* v = section == "[Input1]" ? &sys.input : section == "[Output1]" ? &sys.output : nullptr;
    if (section == "[Rules]") {
      int i = 0, o = 0;
      char comma = 0;
      std::istringstream r(line);
      if (!(r >> i >> comma >> o) || comma != ',') return std::nullopt;
      if (i < 1 || o < 1 || i > static_cast<int>(sys.input.sets.size()) || o > static_cast<int>(sys.output.sets.size()))
        return std::nullopt;
      sys.rules.emplace_back(i - 1, o - 1);
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) return std::nullopt;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    if (section == "[System]" && key == "Name") sys.name = value;
    if (!v) continue;
    if (key == "Name") {
      v->name = value;
    } else if (key == "Range") {
      if (value.size() < 2 || value.front() != '[' || value.back() != ']') return std::nullopt;
      std::istringstream r(value.substr(1, value.size() - 2));
      std::string lo, hi;
      r >> lo >> hi;
      const auto l = finite_number(lo), h = finite_number(hi);
      if (!l || !h) return std::nullopt;
      v->lo = *l;
      v->hi = *h;
    } else if (key.rfind("MF", 0) == 0) {
      const auto open = value.find(",[");
      if (open == std::string::npos || value.back() != ']' || value.find("'trimf'") == std::string::npos)
        return std::nullopt;
      std::istringstream r(value.substr(open + 2, value.size() - open - 3));
      std::string a, b, c;
      r >> a >> b >> c;
      const auto x = finite_number(a), y = finite_number(b), z = finite_number(c);
      if (!x || !y || !z) return std::nullopt;
      v->sets.push_back({value.substr(0, value.find(':')), *x, *y, *z});
    }
  }
  if (sys.rules.empty() || !well_ordered(sys.input) || !well_ordered(sys.output)) return std::nullopt;
  return sys;
}

}  // namespace pneuforce::fuzz
