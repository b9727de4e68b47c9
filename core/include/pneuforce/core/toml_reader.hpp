#pragma once
// Strict reading of TOML configuration: every key must be known, every value of the right type
// and inside its range, and every fault is reported as one line "FILE:LINE:COL: key 'a.b': ...".
// A TableReader remembers the keys that were read; finish() refuses the ones that were not.
#include <cmath>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include <toml++/toml.h>

namespace pneuforce {

// Parses a TOML file or string; a syntax error becomes an InputError with line and column.
toml::table parse_toml_file(const std::string& path);
toml::table parse_toml_string(std::string_view text, const std::string& source_name);

class TableReader {
 public:
  // `prefix` is the dotted path of this table ("" for the root), used in messages.
  TableReader(const toml::table& table, std::string source, std::string prefix = "");

  bool has(std::string_view key) const;
  // Reads a number (integers are accepted as numbers). Missing key: the fallback is returned.
  double number(std::string_view key, double fallback);
  std::optional<double> optional_number(std::string_view key);
  double required_number(std::string_view key);
  // An integer setting read as a number: a whole number in [lo, hi), else refused with
  // `expected` (casting 3e110, inf or nan to an integer is undefined;
  // found by the fuzzers in three loaders). Missing key: the fallback, exactly (a 64-bit seed
  // does not survive a round trip through double).
  template <class Int>
  Int whole_number(std::string_view key, Int fallback, double lo, double hi, const std::string& expected) {
    const std::optional<double> v = optional_number(key);
    if (!v) return fallback;
    if (!(*v >= lo && *v < hi && *v == std::floor(*v))) fail(key, expected);
    return static_cast<Int>(*v);
  }
  bool boolean(std::string_view key, bool fallback);
  std::string string(std::string_view key, const std::string& fallback);
  std::optional<std::string> optional_string(std::string_view key);
  // A sub-table; nullopt when absent. The key counts as read.
  std::optional<TableReader> table(std::string_view key);
  // Iterates over every key of this table (each then counts as read).
  void for_each(const std::function<void(const std::string& key, const toml::node& value)>& fn);

  // Throws InputError naming the first key that was never read.
  void finish() const;
  // Throws InputError "FILE:LINE:COL: key 'prefix.key': message" for a key of this table.
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;

  const std::string& source() const { return source_; }
  std::string path_of(std::string_view key) const;
  const toml::table& raw() const { return *table_; }

 private:
  const toml::node* node(std::string_view key);
  const toml::table* table_;
  std::string source_;
  std::string prefix_;
  std::set<std::string, std::less<>> read_;
};

}  // namespace pneuforce
