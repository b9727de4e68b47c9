pneuforce_library(core
  SOURCES src/error.cpp src/file.cpp src/toml_reader.cpp src/toml_writer.cpp src/version.cpp
  DEPS tomlplusplus::tomlplusplus)
target_compile_definitions(pneuforce_core PRIVATE
  PNEUFORCE_VERSION="${PROJECT_VERSION}" PNEUFORCE_GIT_COMMIT="${PNEUFORCE_GIT_COMMIT}")
