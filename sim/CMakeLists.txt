pneuforce_library(sim
  SOURCES src/scenario.cpp src/metrics.cpp src/episode.cpp
  DEPS pneuforce::plant pneuforce::controller)
