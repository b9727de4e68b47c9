#pragma once
// The command registry of the pneuforce binary and the conventions every command shares:
// --db FILE (default $PNEUFORCE_DB, else pneuforce.db), --json for machine output on stdout,
// --quiet to silence progress on stderr. A command signals failure by throwing: InputError for
// bad input (exit 1) or CommandFailed with its own exit code.
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace pneuforce::app {

using SetupFn = void (*)(CLI::App& root);

// Called from a static initializer in each cmd_*.cpp; returns true.
bool register_command(const char* name, SetupFn setup);
// Every registered command, sorted by name.
std::vector<std::pair<std::string, SetupFn>> registered_commands();

class CommandFailed : public std::runtime_error {
 public:
  CommandFailed(int exit_code, const std::string& message) : std::runtime_error(message), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

std::string default_db_path();
void add_db_option(CLI::App* command, std::string* db_path);
void add_json_option(CLI::App* command, bool* json);
void add_quiet_option(CLI::App* command, bool* quiet);
// A whole number >= minimum, refused in one line that says so ("--restarts: expected a whole
// number >= 1, got 0"), instead of CLI11's range check, which prints the limits of a double.
CLI::Validator whole_number_at_least(long long minimum);

}  // namespace pneuforce::app
