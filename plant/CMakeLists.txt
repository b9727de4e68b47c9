pneuforce_library(plant
  SOURCES src/params.cpp src/simulated_rig.cpp
  DEPS pneuforce::core)
