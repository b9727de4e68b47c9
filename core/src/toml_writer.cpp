#include "pneuforce/core/toml_writer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace pneuforce {

std::string exact_double(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, value);
  std::string s(buf, res.ptr);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string toml_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char esc[8];
          std::snprintf(esc, sizeof esc, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += esc;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

TomlWriter& TomlWriter::comment(std::string_view text) {
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    text_ += "# ";
    text_ += text.substr(start, end - start);
    text_ += "\n";
    start = end + 1;
  }
  return *this;
}

TomlWriter& TomlWriter::table(std::string_view dotted_name) {
  if (!text_.empty()) text_ += "\n";
  text_ += "[";
  text_ += dotted_name;
  text_ += "]\n";
  return *this;
}

TomlWriter& TomlWriter::raw(std::string_view key, std::string_view toml_value) {
  text_ += key;
  text_ += " = ";
  text_ += toml_value;
  text_ += "\n";
  return *this;
}

TomlWriter& TomlWriter::number(std::string_view key, double value, std::string_view unit) {
  raw(key, exact_double(value));
  if (!unit.empty()) {
    text_.pop_back();
    text_ += "  # ";
    text_ += unit;
    text_ += "\n";
  }
  return *this;
}

TomlWriter& TomlWriter::integer(std::string_view key, std::int64_t value) { return raw(key, std::to_string(value)); }
TomlWriter& TomlWriter::boolean(std::string_view key, bool value) { return raw(key, value ? "true" : "false"); }
TomlWriter& TomlWriter::string(std::string_view key, std::string_view value) { return raw(key, toml_string(value)); }

}  // namespace pneuforce
