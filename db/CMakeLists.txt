pneuforce_library(db
  SOURCES src/rig_log_write.cpp
  DEPS pneuforce::core)
