#include "command.hpp"

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <string>

namespace pneuforce::app {

namespace {
std::vector<std::pair<std::string, SetupFn>>& registry() {
  static std::vector<std::pair<std::string, SetupFn>> commands;
  return commands;
}
}  // namespace

bool register_command(const char* name, SetupFn setup) {
  registry().emplace_back(name, setup);
  return true;
}

std::vector<std::pair<std::string, SetupFn>> registered_commands() {
  auto commands = registry();
  std::sort(commands.begin(), commands.end());
  return commands;
}

std::string default_db_path() {
  if (const char* env = std::getenv("PNEUFORCE_DB"); env && *env) return env;
  return "pneuforce.db";
}

void add_db_option(CLI::App* command, std::string* db_path) {
  *db_path = default_db_path();
  command->add_option("--db", *db_path, "SQLite run database (default $PNEUFORCE_DB or pneuforce.db)")
      ->capture_default_str();
}

CLI::Validator whole_number_at_least(long long minimum) {
  return CLI::Validator(
      [minimum](std::string& text) {
        const std::string expected = "expected a whole number >= " + std::to_string(minimum) + ", got " + text;
        std::size_t used = 0;
        long long value = 0;
        try {
          value = std::stoll(text, &used);
        } catch (const std::exception&) {
          return expected;
        }
        return used == text.size() && value >= minimum ? std::string() : expected;
      },
      "INT>=" + std::to_string(minimum));
}

void add_json_option(CLI::App* command, bool* json) {
  command->add_flag("--json", *json, "Machine-readable JSON on stdout");
}

void add_quiet_option(CLI::App* command, bool* quiet) {
  command->add_flag("--quiet,-q", *quiet, "No progress on stderr");
}

}  // namespace pneuforce::app
