#include "pneuforce/core/error.hpp"

namespace pneuforce {

namespace {
// Every control character spelled as an escape (\n, \t, \x01): messages quote input (the
// TOML parser quotes what it saw, keys may hold any character), and a quoted newline must not
// split the one line a user sees.
std::string one_line(const std::string& message) {
  std::string out;
  out.reserve(message.size());
  for (const char ch : message) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c != 0x7f) {
      out += ch;
    } else if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\r') {
      out += "\\r";
    } else if (ch == '\t') {
      out += "\\t";
    } else {
      static const char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xf];
    }
  }
  return out;
}
}  // namespace

std::string located(const std::string& file, int line, int column, const std::string& message) {
  std::string out = file.empty() ? std::string("<input>") : file;
  if (line > 0) {
    out += ":" + std::to_string(line);
    if (column > 0) out += ":" + std::to_string(column);
  }
  return one_line(out + ": " + message);
}

}  // namespace pneuforce
