# Identification: experiments on the simulated rig and the Ceres output-error fit. fit.cpp is
# the only translation unit with autodiff templates (build time on 2 cores).
pneuforce_library(identify
  SOURCES src/options.cpp src/config.cpp src/log_data.cpp src/fit.cpp src/covariance.cpp src/free_run.cpp src/report.cpp src/diagnostics.cpp
          src/identify.cpp src/experiment.cpp src/study.cpp src/idim.cpp
  DEPS pneuforce::plant pneuforce::sim pneuforce::db pneuforce::core Ceres::ceres)
# The Monte Carlo study of the intervals (docs/identification.md), a command, not a test.
if(PNEUFORCE_BUILD_BENCH)
  add_executable(identify_study tools/identify_study.cpp)
  target_link_libraries(identify_study PRIVATE pneuforce::identify)
  pneuforce_warnings(identify_study)
endif()
