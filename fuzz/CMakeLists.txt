# Fuzz targets for every loader of files that other programs write (docs/reliability.md).
# With clang each target is a libFuzzer program (scripts/fuzz.sh runs them, the `fuzz` preset
# builds them). With any other compiler the same entry points are linked to replay_main.cpp and
# registered with ctest (label fuzz_replay): every seed-corpus file and every regression in
# fuzz/regressions/ then runs through the loaders in the asan suite, so a crash the fuzzer found
# stays a failing test until it is fixed.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(default_engine libfuzzer)
else()
  set(default_engine replay)
endif()
set(PNEUFORCE_FUZZ_ENGINE ${default_engine} CACHE STRING "libfuzzer or replay")

add_library(pneuforce_fuzz_support INTERFACE)
target_include_directories(pneuforce_fuzz_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# scripts/fuzz.sh builds this one target: every fuzz program, and nothing else of the project
# that they do not link.
add_custom_target(fuzz_all)

function(pneuforce_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(fuzz_${name} ${name}.cpp)
  add_dependencies(fuzz_all fuzz_${name})
  target_link_libraries(fuzz_${name} PRIVATE pneuforce_fuzz_support ${ARG_DEPS})
  pneuforce_warnings(fuzz_${name})
  if(PNEUFORCE_FUZZ_ENGINE STREQUAL "libfuzzer")
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(fuzz_${name} PRIVATE replay_main.cpp)
    add_test(NAME fuzz_replay.${name}
             COMMAND fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fuzz_replay)
  endif()
endfunction()

pneuforce_fuzz_target(rig_log DEPS pneuforce::db)
pneuforce_fuzz_target(log_profile DEPS pneuforce::db)
pneuforce_fuzz_target(plant_params DEPS pneuforce::plant)
pneuforce_fuzz_target(controller_config DEPS pneuforce::controller)
pneuforce_fuzz_target(rig_config DEPS pneuforce::rig)
pneuforce_fuzz_target(identify_config DEPS pneuforce::identify)
pneuforce_fuzz_target(tune_config DEPS pneuforce::tune nlohmann_json::nlohmann_json)
pneuforce_fuzz_target(fuzzy_export DEPS pneuforce::controller)
