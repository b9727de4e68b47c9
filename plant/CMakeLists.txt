# Eigen is public because identification (and the tests) run the templated model with
# ceres::Jet, whose header needs Eigen/Core.
pneuforce_library(plant
  SOURCES src/params.cpp src/simulated_rig.cpp
  DEPS pneuforce::core Eigen3::Eigen)
