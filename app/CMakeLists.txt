# The one CLI binary. Each command lives in its own cmd_*.cpp and registers itself, so that a
# new command is a new file and main.cpp never changes. A command parses its options, makes one
# call into workflow/ (or a stage's library for what stores nothing) and prints the result.
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(pneuforce main.cpp command.cpp child_process.cpp demo.cpp demo_view.cpp progress.cpp ${command_sources})
target_link_libraries(pneuforce PRIVATE pneuforce::workflow pneuforce::reports pneuforce::identify pneuforce::tune
  pneuforce::sim pneuforce::db pneuforce::plant pneuforce::controller pneuforce::core CLI11::CLI11 nlohmann_json::nlohmann_json)
pneuforce_warnings(pneuforce)
