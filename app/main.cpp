// pneuforce: identify, tune, deploy and compare force controllers for pneumatic cylinders.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "command.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/core/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pneuforce: force control workbench for pneumatic cylinders (identify, tune, deploy, compare)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(pneuforce::software_version()) + " (" + pneuforce::git_commit() + ")");
  for (const auto& [name, setup] : pneuforce::app::registered_commands()) setup(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const pneuforce::InputError& e) {
    std::fprintf(stderr, "pneuforce: error: %s\n", e.what());
    return 1;
  } catch (const pneuforce::app::CommandFailed& e) {
    std::fprintf(stderr, "pneuforce: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pneuforce: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
