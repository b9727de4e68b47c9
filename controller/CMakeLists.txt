pneuforce_library(controller
  SOURCES src/pi.cpp src/factory.cpp
  DEPS pneuforce::core)
