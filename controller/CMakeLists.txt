pneuforce_library(controller
  SOURCES src/pi.cpp src/factory.cpp src/mamdani.cpp src/fuzzy_tuner.cpp src/smfc_config.cpp
          src/defaults.cpp src/friction_compensation.cpp src/sliding_mode.cpp src/config.cpp
          src/config_save.cpp src/export.cpp src/equivalent_control.cpp src/inverse_flow.cpp
          src/equivalent_toml.cpp
  DEPS pneuforce::core pneuforce::plant)
