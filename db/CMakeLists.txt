# The run database: the rig-log format, log profiles (plain CSV and .mat through libmatio)
# and the SQLite store of every run (docs/schema.md).
pneuforce_library(db
  SOURCES
    src/rig_log_write.cpp src/rig_log_read.cpp
    src/sqlite.cpp src/schema.cpp src/run_id.cpp
    src/store.cpp src/store_records.cpp src/store_samples.cpp src/sample_blocks.cpp src/sample_writer.cpp
    src/stop_signal.cpp src/run_io.cpp src/compare.cpp
    src/log_profile.cpp src/log_profile_read.cpp src/log_read_csv.cpp src/log_timing.cpp src/mat_file.cpp
  DEPS pneuforce::core SQLite::SQLite3 Threads::Threads nlohmann_json::nlohmann_json
       tomlplusplus::tomlplusplus PkgConfig::MATIO)
