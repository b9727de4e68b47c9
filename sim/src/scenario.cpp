#include "pneuforce/sim/scenario.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "pneuforce/core/error.hpp"

namespace pneuforce::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;

Scenario cycloid() {
  Scenario s;
  s.name = "cycloid";
  s.shape = ReferenceShape::cycloid;
  s.duration_s = 4.0;
  s.f0_n = 20.0;
  return s;
}

Scenario sine(const std::string& name, double frequency_hz, double duration_s) {
  Scenario s;
  s.name = name;
  s.shape = ReferenceShape::sine;
  s.frequency_hz = frequency_hz;
  s.duration_s = duration_s;
  s.f0_n = 50.0;
  return s;
}

// A validation multisine around 150 N: three incommensurate tones, peak below 100 N.
Scenario multisine() {
  Scenario s;
  s.name = "multisine";
  s.shape = ReferenceShape::multisine;
  s.duration_s = 10.0;
  s.mean_n = 150.0;
  s.components = {{50.0, 0.3, 0.0}, {30.0, 1.1, 1.0}, {15.0, 3.7, 2.0}};
  s.f0_n = 150.0 + 30.0 * std::sin(1.0) + 15.0 * std::sin(2.0);
  return s;
}

// Validation steps between force levels with smooth (septic) transitions.
Scenario smooth_steps() {
  Scenario s;
  s.name = "smooth-steps";
  s.shape = ReferenceShape::smooth_steps;
  s.step_levels_n = {50.0, 150.0, 90.0, 210.0, 120.0, 60.0};
  s.hold_s = 1.0;
  s.transition_s = 0.3;
  s.duration_s = 6.0;
  s.f0_n = 50.0;
  return s;
}

// The septic smoothstep and its first three derivatives in u.
void septic(double u, double out[4]) {
  const double u2 = u * u, u3 = u2 * u, u4 = u3 * u;
  out[0] = u4 * (35.0 - 84.0 * u + 70.0 * u2 - 20.0 * u3);
  out[1] = u3 * (140.0 - 420.0 * u + 420.0 * u2 - 140.0 * u3);
  out[2] = u2 * (420.0 - 1680.0 * u + 2100.0 * u2 - 840.0 * u3);
  out[3] = u * (840.0 - 5040.0 * u + 8400.0 * u2 - 4200.0 * u3);
}

std::optional<double> parse_number(std::string_view text) {
  double value = 0.0;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}
}  // namespace

controller::Reference Scenario::at(double t) const {
  controller::Reference r;
  r.has_derivatives = true;
  switch (shape) {
    case ReferenceShape::cycloid: {
      const double range = high_n - low_n;
      if (t >= rise_s) {
        r.f = high_n;
      } else {
        const double tau = std::max(t, 0.0) / rise_s;
        r.f = low_n + range * (tau - std::sin(2.0 * kPi * tau) / (2.0 * kPi));
        r.df = range / rise_s * (1.0 - std::cos(2.0 * kPi * tau));
        r.ddf = range / (rise_s * rise_s) * 2.0 * kPi * std::sin(2.0 * kPi * tau);
        r.dddf = range / (rise_s * rise_s * rise_s) * 4.0 * kPi * kPi * std::cos(2.0 * kPi * tau);
      }
      break;
    }
    case ReferenceShape::sine: {
      const double w = 2.0 * kPi * frequency_hz;
      r.f = mean_n - amplitude_n * std::cos(w * t);
      r.df = amplitude_n * w * std::sin(w * t);
      r.ddf = amplitude_n * w * w * std::cos(w * t);
      r.dddf = -amplitude_n * w * w * w * std::sin(w * t);
      break;
    }
    case ReferenceShape::multisine: {
      r.f = mean_n;
      for (const auto& c : components) {
        const double w = 2.0 * kPi * c.frequency_hz;
        r.f += c.amplitude_n * std::sin(w * t + c.phase_rad);
        r.df += c.amplitude_n * w * std::cos(w * t + c.phase_rad);
        r.ddf -= c.amplitude_n * w * w * std::sin(w * t + c.phase_rad);
        r.dddf -= c.amplitude_n * w * w * w * std::cos(w * t + c.phase_rad);
      }
      break;
    }
    case ReferenceShape::smooth_steps: {
      if (step_levels_n.empty()) break;
      const auto last = static_cast<long long>(step_levels_n.size()) - 1;
      const long long k = std::clamp(static_cast<long long>(std::floor(std::max(t, 0.0) / hold_s)), 0LL, last);
      r.f = step_levels_n[static_cast<std::size_t>(k)];
      const double into = t - static_cast<double>(k) * hold_s;  // time since this level began
      if (k > 0 && into < transition_s) {
        const double from = step_levels_n[static_cast<std::size_t>(k - 1)], jump = r.f - from, T = transition_s;
        double sp[4];
        septic(into / T, sp);
        r.f = from + jump * sp[0];
        r.df = jump * sp[1] / T;
        r.ddf = jump * sp[2] / (T * T);
        r.dddf = jump * sp[3] / (T * T * T);
      }
      break;
    }
    case ReferenceShape::table: {
      r.has_derivatives = false;
      if (table_t.empty()) break;
      if (t <= table_t.front()) {
        r.f = table_f.front();
        break;
      }
      if (t >= table_t.back()) {
        r.f = table_f.back();
        break;
      }
      const auto it = std::upper_bound(table_t.begin(), table_t.end(), t);
      const std::size_t i = static_cast<std::size_t>(it - table_t.begin());
      const double span = table_t[i] - table_t[i - 1];
      const double w = (t - table_t[i - 1]) / span;
      r.f = table_f[i - 1] + w * (table_f[i] - table_f[i - 1]);
      r.df = (table_f[i] - table_f[i - 1]) / span;
      break;
    }
  }
  return r;
}

std::vector<Scenario> reference_scenarios() {
  std::vector<Scenario> out = {cycloid(), sine("sine-low", 0.5, 10.0), sine("sine-high", 2.0, 5.0)};
  for (int i = 0; i < 3; ++i) {
    Scenario p3 = out[static_cast<std::size_t>(i)];
    p3.name += "-p3";
    p3.payload_kg = 3.0;
    out.push_back(p3);
  }
  return out;
}

std::vector<std::string> scenario_names() {
  std::vector<std::string> names;
  for (const auto& s : reference_scenarios()) names.push_back(s.name);
  names.emplace_back("multisine");
  names.emplace_back("smooth-steps");
  names.emplace_back("sine-<F>hz");
  return names;
}

std::optional<Scenario> find_scenario(const std::string& name) {
  std::string base = name;
  std::optional<double> payload;
  if (const auto dash = name.rfind("-p"); dash != std::string::npos) {
    if (auto kg = parse_number(std::string_view(name).substr(dash + 2)); kg && *kg >= 0.0) {
      payload = *kg;
      base = name.substr(0, dash);
    }
  }
  std::optional<Scenario> found;
  if (base == "cycloid")
    found = cycloid();
  else if (base == "sine-low")
    found = sine("sine-low", 0.5, 10.0);
  else if (base == "sine-high")
    found = sine("sine-high", 2.0, 5.0);
  else if (base == "multisine")
    found = multisine();
  else if (base == "smooth-steps")
    found = smooth_steps();
  else if (base.starts_with("sine-") && base.ends_with("hz")) {
    auto f = parse_number(std::string_view(base).substr(5, base.size() - 7));
    if (f && *f > 0.0 && *f <= 50.0) found = sine(base, *f, std::clamp(10.0 / *f, 2.0, 10.0));
  }
  if (!found) return std::nullopt;
  found->name = name;
  if (payload) found->payload_kg = *payload;
  return found;
}

Scenario scenario_from_csv(const std::string& path, double f0_n, double payload_kg) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open reference file");
  Scenario s;
  s.name = "csv:" + path;
  s.shape = ReferenceShape::table;
  s.f0_n = f0_n;
  s.payload_kg = payload_kg;
  std::string line;
  int line_no = 0;
  int t_col = -1, f_col = -1, columns = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string_view> fields;
    std::size_t start = 0;
    while (true) {
      const auto comma = line.find(',', start);
      fields.emplace_back(
          std::string_view(line).substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (t_col < 0) {
      columns = static_cast<int>(fields.size());
      for (int i = 0; i < columns; ++i) {
        if (fields[static_cast<std::size_t>(i)] == "t") t_col = i;
        if (fields[static_cast<std::size_t>(i)] == "f_ref") f_col = i;
      }
      if (t_col < 0 || f_col < 0)
        throw InputError(located(path, line_no, 1, "expected a header row naming columns 't' and 'f_ref'"));
      continue;
    }
    if (static_cast<int>(fields.size()) != columns)
      throw InputError(located(
          path, line_no, 1, "expected " + std::to_string(columns) + " fields, got " + std::to_string(fields.size())));
    auto column_of = [&](int index) {
      int col = 1;
      for (int i = 0; i < index; ++i) col += static_cast<int>(fields[static_cast<std::size_t>(i)].size()) + 1;
      return col;
    };
    auto t = parse_number(fields[static_cast<std::size_t>(t_col)]);
    if (!t) throw InputError(located(path, line_no, column_of(t_col), "column 't': expected a finite number"));
    auto f = parse_number(fields[static_cast<std::size_t>(f_col)]);
    if (!f) throw InputError(located(path, line_no, column_of(f_col), "column 'f_ref': expected a finite number"));
    if (!s.table_t.empty() && !(*t > s.table_t.back()))
      throw InputError(located(path, line_no, column_of(t_col), "column 't': time must strictly increase"));
    s.table_t.push_back(*t);
    s.table_f.push_back(*f);
  }
  if (s.table_t.size() < 2) throw InputError(path + ": expected at least two reference rows");
  s.duration_s = s.table_t.back();
  return s;
}

}  // namespace pneuforce::sim

namespace pneuforce::sim {

std::vector<Scenario> scenarios_by_name(const std::vector<std::string>& names) {
  std::vector<Scenario> out;
  for (const auto& entry : names) {
    std::size_t start = 0;
    do {
      const std::size_t comma = std::min(entry.find(',', start), entry.size());
      const std::string name = entry.substr(start, comma - start);
      start = comma + 1;
      if (name == "all") {
        for (auto& s : reference_scenarios()) out.push_back(s);
        continue;
      }
      auto s = find_scenario(name);
      if (!s)
        throw InputError(
            "unknown scenario '" + name +
            "' (expected all, cycloid, sine-low, sine-high, multisine, smooth-steps, sine-<F>hz, optionally with "
            "-p<kg>)");
      out.push_back(*s);
    } while (start <= entry.size());
  }
  return out;
}

}  // namespace pneuforce::sim
