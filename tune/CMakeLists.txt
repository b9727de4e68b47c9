# Tuning: the controller's unit-box parameterisation, the closed-loop objective on the
# identified model (parallel, deterministic), robust plant variants and the NLopt search.
pneuforce_library(tune
  SOURCES src/parameterisation.cpp src/worker_pool.cpp src/objective.cpp src/robust.cpp src/tune.cpp src/presets.cpp
          src/report.cpp src/config.cpp src/rank_agreement.cpp
  DEPS pneuforce::controller pneuforce::sim NLopt::nlopt_cxx Threads::Threads
       Eigen3::Eigen nlohmann_json::nlohmann_json)

# The evidence program of docs/tuning.md: tunes every controller and prints the tables.
if(PNEUFORCE_BUILD_BENCH)
  add_executable(tune_evidence evidence/tune_evidence.cpp)
  target_link_libraries(tune_evidence PRIVATE pneuforce::tune pneuforce::workflow)
  pneuforce_warnings(tune_evidence)
endif()
