// Log profiles read strictly from TOML: every key known, every unit one the channel can have.
#include <cmath>
#include <fstream>
#include <sstream>

#include "pneuforce/core/error.hpp"
#include "pneuforce/core/toml_reader.hpp"
#include "pneuforce/db/log_profile.hpp"

namespace pneuforce::db {
namespace {

struct UnitName {
  Unit unit;
  const char* name;
};
constexpr UnitName kUnits[] = {{Unit::Pa, "Pa"},     {Unit::kPa, "kPa"},   {Unit::MPa, "MPa"},     {Unit::bar, "bar"},
                               {Unit::psi, "psi"},   {Unit::m, "m"},       {Unit::mm, "mm"},       {Unit::um, "um"},
                               {Unit::s, "s"},       {Unit::ms, "ms"},     {Unit::us, "us"},       {Unit::sample, "sample"},
                               {Unit::N, "N"},       {Unit::kN, "kN"},     {Unit::V, "V"},         {Unit::mV, "mV"},
                               {Unit::mV_per_V, "mV/V"}, {Unit::normalized, "1"}, {Unit::percent, "%"}};

constexpr const char* kChannelNames[kChannelCount] = {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref", "ps"};

enum class Quantity { time, command, pressure, position, force };

Quantity quantity_of(Channel c) {
  switch (c) {
    case Channel::t: return Quantity::time;
    case Channel::u1: case Channel::u2: return Quantity::command;
    case Channel::p1: case Channel::p2: case Channel::ps: return Quantity::pressure;
    case Channel::x: return Quantity::position;
    default: return Quantity::force;
  }
}

bool is_voltage(Unit u) { return u == Unit::V || u == Unit::mV || u == Unit::mV_per_V; }

// The units a quantity accepts, as the message lists them.
const char* allowed_units(Quantity q) {
  switch (q) {
    case Quantity::time: return "s, ms, us or sample";
    case Quantity::command: return "1 (normalized to [-1, 1]), %, V or mV";
    case Quantity::pressure: return "Pa, kPa, MPa, bar, psi, V or mV";
    case Quantity::position: return "m, mm, um, V or mV";
    default: return "N, kN, V, mV or mV/V";
  }
}

bool allows(Quantity q, Unit u) {
  switch (q) {
    case Quantity::time: return u == Unit::s || u == Unit::ms || u == Unit::us || u == Unit::sample;
    case Quantity::command: return u == Unit::normalized || u == Unit::percent || u == Unit::V || u == Unit::mV;
    case Quantity::pressure:
      return u == Unit::Pa || u == Unit::kPa || u == Unit::MPa || u == Unit::bar || u == Unit::psi || u == Unit::V || u == Unit::mV;
    case Quantity::position: return u == Unit::m || u == Unit::mm || u == Unit::um || u == Unit::V || u == Unit::mV;
    default: return u == Unit::N || u == Unit::kN || is_voltage(u);
  }
}

Unit si_unit(Quantity q) {
  switch (q) {
    case Quantity::time: return Unit::s;
    case Quantity::command: return Unit::normalized;
    case Quantity::pressure: return Unit::Pa;
    case Quantity::position: return Unit::m;
    default: return Unit::N;
  }
}

int line_of(const toml::node& n) { return static_cast<int>(n.source().begin.line); }

ChannelMap read_channel(TableReader& t, Channel c, LogFormat format) {
  ChannelMap m;
  m.mapped = true;
  m.line = line_of(t.raw());
  if (const toml::node* n = t.raw().get(format == LogFormat::mat ? "variable" : "column")) m.line = line_of(*n);
  const Quantity q = quantity_of(c);
  if (format == LogFormat::csv && t.has("variable"))
    t.fail("variable", "a CSV profile maps columns: use column = \"header name\" or column = 1-based index");
  if (format == LogFormat::mat) {
    m.column = t.optional_string("variable").value_or("");
    if (m.column.empty()) t.fail("variable", "is required: the name of the MAT variable that holds the channel");
    m.index = t.whole_number<int>("column", 0, 1, 1e6, "expected a 1-based column of the variable's matrix");
  } else if (const toml::node* n = t.raw().get("column"); n && n->is_string()) {
    m.column = *t.optional_string("column");
    if (m.column.empty()) t.fail("column", "expected a header name, found an empty one");
  } else if (n) {
    m.index = t.whole_number<int>("column", 0, 1, 1e6, "expected a header name or a 1-based column index");
  } else {
    t.fail("column", "is required: the channel's header name or 1-based column index");
  }
  const auto unit_text = t.optional_string("unit");
  if (!unit_text) {
    m.unit = si_unit(q);
  } else {
    bool found = false;
    for (const auto& u : kUnits)
      if (*unit_text == u.name) m.unit = u.unit, found = true;
    if (!found || !allows(q, m.unit))
      t.fail("unit", std::string(found ? "not a unit of " : "unknown unit '" + *unit_text + "' for ") + "channel '" +
                         kChannelNames[static_cast<int>(c)] + "' (expected " + allowed_units(q) + ")");
  }
  if (is_voltage(m.unit)) {
    if (!t.has("gain")) t.fail("unit", std::string("a channel in ") + to_string(m.unit) + " needs gain = SI units per " + to_string(m.unit));
    m.gain = t.required_number("gain");
    m.offset = t.number("offset", 0.0);
    if (m.gain == 0.0) t.fail("gain", "expected a nonzero gain");
  } else {
    for (const char* key : {"gain", "offset"})
      if (t.has(key)) t.fail(key, std::string("gain and offset apply to a channel in V, mV or mV/V; this one is in ") + to_string(m.unit));
  }
  const double sign = t.number("sign", 1.0);
  if (sign != 1.0 && sign != -1.0) t.fail("sign", "expected 1 or -1");
  m.sign = sign;
  if (t.has("gauge")) {
    if (q != Quantity::pressure) t.fail("gauge", "only a pressure channel can be gauge");
    m.gauge = t.boolean("gauge", false);
  }
  if (m.unit == Unit::sample && c != Channel::t) t.fail("unit", "only the time channel can be a sample index");
  t.finish();
  return m;
}

char one_character(TableReader& t, std::string_view key, char fallback) {
  const auto s = t.optional_string(key);
  if (!s) return fallback;
  if (*s == "\\t" || *s == "tab") return '\t';
  if (s->size() != 1) t.fail(key, "expected one character (or \"tab\"), found '" + *s + "'");
  return s->front();
}

void read_file_table(TableReader& t, LogProfile& p) {
  const std::string format = t.string("format", "csv");
  if (format == "csv") p.format = LogFormat::csv;
  else if (format == "mat") p.format = LogFormat::mat;
  else t.fail("format", "expected \"csv\" or \"mat\", found '" + format + "'");
  const bool csv = p.format == LogFormat::csv;
  for (const char* key : {"delimiter", "decimal", "skip_lines", "header", "comment"})
    if (!csv && t.has(key)) t.fail(key, "applies to CSV files only (format = \"mat\")");
  if (csv) {
    p.delimiter = one_character(t, "delimiter", ',');
    p.decimal = one_character(t, "decimal", '.');
    if (p.decimal != '.' && p.decimal != ',') t.fail("decimal", "expected \".\" or \",\"");
    if (p.decimal == p.delimiter) t.fail("decimal", "the decimal separator cannot also be the delimiter");
    if (p.delimiter == '"' || p.delimiter == '\n' || p.delimiter == '\r' || p.delimiter == '-' || p.delimiter == '+' ||
        (p.delimiter >= '0' && p.delimiter <= '9') || p.delimiter == 'e' || p.delimiter == 'E')
      t.fail("delimiter", "expected a separator that cannot be part of a number");
    p.skip_lines = t.whole_number<int>("skip_lines", 0, 0, 1e6, "expected a whole number of lines >= 0");
    p.header = t.boolean("header", true);
    p.comment = t.string("comment", "");
  } else {
    p.metadata_struct = t.string("metadata_struct", "");
  }
  if (csv && t.has("metadata_struct")) t.fail("metadata_struct", "applies to MAT files only (format = \"mat\")");
  t.finish();
}

void read_timing_table(TableReader& t, LogProfile& p) {
  p.jitter_tolerance = t.number("jitter_tolerance", 0.25);
  if (!(p.jitter_tolerance > 0.0 && p.jitter_tolerance < 1.0)) t.fail("jitter_tolerance", "expected a fraction of the period in (0, 1)");
  const std::string gaps = t.string("gaps", "refuse");
  if (gaps == "refuse") p.gaps = GapPolicy::refuse;
  else if (gaps == "split") p.gaps = GapPolicy::split;
  else t.fail("gaps", "expected \"refuse\" or \"split\", found '" + gaps + "'");
  const std::string commands = t.string("commands", "per_row");
  if (commands == "per_row") p.commands = HeldResample::per_row;
  else if (commands == "average") p.commands = HeldResample::average;
  else t.fail("commands", "expected \"per_row\" or \"average\", found '" + commands + "'");
  t.finish();
}

// A metadata text as a rig log can carry it: printable, no spaces at its ends (the rig log's
// "# key: value" lines are trimmed when read).
std::string metadata_text(TableReader& t, const char* key, const std::string& s) {
  for (const char c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) t.fail(key, "expected printable text without control characters");
  const std::size_t a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

void read_metadata_table(TableReader& t, LogProfile& p) {
  for (const char* key : {"rig", "name"})
    if (auto s = t.optional_string(key)) p.metadata.emplace_back(key, metadata_text(t, key, *s));
  struct Bound {
    const char* key;
    double lo;
    const char* expected;
  };
  for (const Bound& b : {Bound{"payload_kg", 0.0, "a mass >= 0 kg"}, Bound{"supply_pa", 1e3, "an absolute supply pressure in Pa"},
                         Bound{"bore_m", 1e-4, "a bore diameter in m"}, Bound{"rod_m", 0.0, "a rod diameter in m"},
                         Bound{"stroke_m", 1e-4, "a stroke in m"}, Bound{"sample_period_s", 1e-7, "a period in s"},
                         Bound{"ambient_pa", 1e3, "an absolute ambient pressure in Pa"}}) {
    const auto v = t.optional_number(b.key);
    if (!v) continue;
    if (!(*v >= b.lo)) t.fail(b.key, std::string("expected ") + b.expected);
    p.metadata.emplace_back(b.key, format_number(*v));
    if (std::string_view(b.key) == "sample_period_s") p.sample_period_s = *v;
    if (std::string_view(b.key) == "ambient_pa") p.ambient_pa = *v;
  }
  t.finish();
}

}  // namespace

const char* to_string(Unit unit) {
  for (const auto& u : kUnits)
    if (u.unit == unit) return u.name;
  return "?";
}

const char* to_string(Channel channel) { return kChannelNames[static_cast<int>(channel)]; }

bool is_required(Channel channel) {
  return channel != Channel::f_ref && channel != Channel::ps;
}

bool LogProfile::IsValid(std::string* error) const {
  auto bad = [&](const std::string& why) {
    if (error) *error = source + ": " + why;
    return false;
  };
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const auto ch = static_cast<Channel>(c);
    if (ch == Channel::t && !channels[c].mapped && !sample_period_s)
      return bad("no [channels.t] and no [metadata] sample_period_s: expected one of them (the time of each row)");
    if (ch != Channel::t && is_required(ch) && !channels[c].mapped)
      return bad(std::string("expected a [channels.") + to_string(ch) + "] table (t, u1, u2, p1, p2, x and f are required)");
  }
  if (channel(Channel::t).mapped && channel(Channel::t).unit == Unit::sample && !sample_period_s)
    return bad("channels.t is a sample index: expected [metadata] sample_period_s");
  if (!(jitter_tolerance > 0.0 && jitter_tolerance < 1.0)) return bad("jitter_tolerance: expected a fraction in (0, 1)");
  return true;
}

LogProfile LogProfile::native_mat() {
  LogProfile p;
  p.source = "pneuforce's own .mat layout";
  p.format = LogFormat::mat;
  p.metadata_struct = "meta";
  p.metadata_struct_required = false;
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    const auto ch = static_cast<Channel>(c);
    if (!is_required(ch)) continue;
    ChannelMap& m = p.channels[c];
    m.mapped = true;
    m.column = to_string(ch);
    m.unit = si_unit(quantity_of(ch));
  }
  return p;
}

LogProfile log_profile_from_string(std::string_view text, const std::string& source_name) {
  const toml::table doc = parse_toml_string(text, source_name);
  TableReader root(doc, source_name);
  LogProfile p;
  p.source = source_name;
  if (auto t = root.table("file")) read_file_table(*t, p);
  if (auto t = root.table("timing")) read_timing_table(*t, p);
  if (auto t = root.table("metadata")) read_metadata_table(*t, p);
  if (auto channels = root.table("channels")) {
    channels->for_each([&](const std::string& key, const toml::node& node) {
      std::size_t c = 0;
      while (c < kChannelCount && key != kChannelNames[c]) ++c;
      if (c == kChannelCount)
        channels->fail(key, "unknown channel (expected t, u1, u2, p1, p2, x, f, f_ref or ps)");
      const toml::table* table = node.as_table();
      if (!table) channels->fail(key, "expected a table [channels." + key + "]");
      TableReader t(*table, source_name, "channels." + key);
      p.channels[c] = read_channel(t, static_cast<Channel>(c), p.format);
    });
  }
  root.finish();
  std::string why;
  if (!p.IsValid(&why)) throw InputError(why);
  return p;
}

LogProfile load_log_profile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the log profile for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return log_profile_from_string(buffer.str(), path);
}

}  // namespace pneuforce::db
