#include "pneuforce/core/toml_reader.hpp"

#include <cmath>
#include <sstream>

#include "pneuforce/core/error.hpp"

namespace pneuforce {

namespace {
std::string syntax_message(const toml::parse_error& e, const std::string& source) {
  const auto& where = e.source().begin;
  return located(source, static_cast<int>(where.line), static_cast<int>(where.column),
                 "TOML syntax error: " + std::string(e.description()));
}
}  // namespace

toml::table parse_toml_file(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    if (e.source().begin.line == 0) throw InputError(path + ": cannot read TOML file: " + std::string(e.description()));
    throw InputError(syntax_message(e, path));
  }
}

toml::table parse_toml_string(std::string_view text, const std::string& source_name) {
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw InputError(syntax_message(e, source_name));
  }
}

TableReader::TableReader(const toml::table& table, std::string source, std::string prefix)
    : table_(&table), source_(std::move(source)), prefix_(std::move(prefix)) {}

std::string TableReader::path_of(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
}

void TableReader::fail(std::string_view key, const std::string& message) const {
  const toml::node* n = table_->get(key);
  const auto& where = n ? n->source().begin : table_->source().begin;
  throw InputError(located(source_, static_cast<int>(where.line), static_cast<int>(where.column),
                           "key '" + path_of(key) + "': " + message));
}

bool TableReader::has(std::string_view key) const { return table_->contains(key); }

const toml::node* TableReader::node(std::string_view key) {
  const toml::node* n = table_->get(key);
  if (n) read_.insert(std::string(key));
  return n;
}

std::optional<double> TableReader::optional_number(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  double value = 0.0;
  if (auto i = n->value_exact<int64_t>()) {
    value = static_cast<double>(*i);
  } else if (auto d = n->value_exact<double>()) {
    value = *d;
  } else {
    fail(key, "expected a number");
  }
  if (!std::isfinite(value)) fail(key, "expected a finite number");
  return value;
}

double TableReader::number(std::string_view key, double fallback) { return optional_number(key).value_or(fallback); }

double TableReader::required_number(std::string_view key) {
  auto v = optional_number(key);
  if (!v) fail(key, "is required (a number)");
  return *v;
}

bool TableReader::boolean(std::string_view key, bool fallback) {
  const toml::node* n = node(key);
  if (!n) return fallback;
  auto b = n->value_exact<bool>();
  if (!b) fail(key, "expected true or false");
  return *b;
}

std::optional<std::string> TableReader::optional_string(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  auto s = n->value_exact<std::string>();
  if (!s) fail(key, "expected a string");
  return *s;
}

std::string TableReader::string(std::string_view key, const std::string& fallback) {
  return optional_string(key).value_or(fallback);
}

std::optional<TableReader> TableReader::table(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::table* t = n->as_table();
  if (!t) fail(key, "expected a table");
  return TableReader(*t, source_, path_of(key));
}

void TableReader::for_each(const std::function<void(const std::string&, const toml::node&)>& fn) {
  for (const auto& [key, value] : *table_) {
    read_.insert(std::string(key.str()));
    fn(std::string(key.str()), value);
  }
}

void TableReader::finish() const {
  for (const auto& [key, value] : *table_) {
    if (!read_.contains(key.str())) fail(key.str(), "unknown key");
  }
}

}  // namespace pneuforce
