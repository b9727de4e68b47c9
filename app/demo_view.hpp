#pragma once
// pneuforce demo's output (cmd_demo.cpp parses, runs the chain of demo.hpp and prints with these).
#include <nlohmann/json.hpp>

#include "demo.hpp"

namespace pneuforce::app {

// The identified parameters against the truth, the tunings, the per-case tables, then the
// headline table and the verdict last (where the eye lands).
void print_demo(const DemoResult& result, const DemoOptions& options);
// The whole result as `pneuforce demo --json` prints it.
nlohmann::ordered_json demo_json(const DemoResult& result, const DemoOptions& options);

}  // namespace pneuforce::app
