#pragma once
// Writing TOML beside the strict reader (toml_reader.hpp): every configuration the workbench
// stores or exports is written through these, so that what is written reads back exactly.
#include <cstdint>
#include <string>
#include <string_view>

namespace pneuforce {

// The shortest text that reads back as exactly `value` (std::to_chars), always with a '.' or an
// exponent so that TOML reads it as a float: 1.0, 0.1, 0.3333333333333333, -2e+20. Non-finite
// values are TOML's inf, -inf and nan.
std::string exact_double(double value);
// A TOML basic string with quotes and escapes: "a \"b\"\n".
std::string toml_string(std::string_view text);

// Appends key = value lines and [table] headers, in the order they are written.
class TomlWriter {
 public:
  TomlWriter& comment(std::string_view text);       // "# text" (one line per line of text)
  TomlWriter& table(std::string_view dotted_name);  // a blank line, then [dotted_name]
  TomlWriter& number(std::string_view key, double value, std::string_view unit = "");  // unit: a trailing comment
  TomlWriter& integer(std::string_view key, std::int64_t value);
  TomlWriter& boolean(std::string_view key, bool value);
  TomlWriter& string(std::string_view key, std::string_view value);
  TomlWriter& raw(std::string_view key, std::string_view toml_value);  // an array or inline table already formatted

  const std::string& str() const { return text_; }

 private:
  std::string text_;
};

}  // namespace pneuforce
