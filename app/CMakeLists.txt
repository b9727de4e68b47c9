# The one CLI binary. Each command lives in its own cmd_*.cpp and registers itself, so that a
# new command is a new file and main.cpp never changes.
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(pneuforce main.cpp command.cpp trace_log.cpp child_process.cpp progress.cpp ${command_sources})
target_link_libraries(pneuforce PRIVATE pneuforce::core pneuforce::plant pneuforce::controller
  pneuforce::sim pneuforce::db pneuforce::identify pneuforce::tune pneuforce::rig pneuforce::reports
  CLI11::CLI11 nlohmann_json::nlohmann_json)
pneuforce_warnings(pneuforce)
