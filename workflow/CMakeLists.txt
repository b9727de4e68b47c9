# The chain's contracts between the stages and the command line: what each stage stores as a
# run and reads back from another's (artifacts, lineage, the identification record), where a
# plant or a controller comes from, and each stage as one call that records a run.
pneuforce_library(workflow
  SOURCES src/lineage.cpp src/run_scope.cpp src/termination.cpp src/sources.cpp
          src/identification.cpp src/identify.cpp src/tune.cpp src/tune_options.cpp src/deploy.cpp src/simulate.cpp src/trace_log.cpp
          src/experiment.cpp src/runs.cpp
  DEPS pneuforce::core pneuforce::plant pneuforce::controller pneuforce::sim pneuforce::db pneuforce::identify
       pneuforce::tune pneuforce::rig nlohmann_json::nlohmann_json)
