# Identification: experiments on the simulated rig and the Ceres output-error fit. fit.cpp is
# the only translation unit with autodiff templates (build time on 2 cores).
pneuforce_library(identify
  SOURCES src/options.cpp src/config.cpp src/log_data.cpp src/fit.cpp src/free_run.cpp src/report.cpp
          src/identify.cpp src/experiment.cpp
  DEPS pneuforce::plant pneuforce::sim pneuforce::db pneuforce::core Ceres::ceres)
