# The run database: the rig-log format, and the SQLite store of every run (docs/schema.md).
pneuforce_library(db
  SOURCES
    src/rig_log_write.cpp src/rig_log_read.cpp
    src/sqlite.cpp src/schema.cpp src/run_id.cpp
    src/store.cpp src/store_records.cpp src/store_samples.cpp src/sample_rows.cpp src/sample_writer.cpp
    src/stop_signal.cpp src/run_io.cpp src/compare.cpp
  DEPS pneuforce::core SQLite::SQLite3 Threads::Threads nlohmann_json::nlohmann_json)
