pneuforce_library(db
  SOURCES src/rig_log_write.cpp src/rig_log_read.cpp
  DEPS pneuforce::core)
