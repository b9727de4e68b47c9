# One place for warning flags, so that every library and test builds the same way.
# -Wno-restrict: GCC 12's false positives inside libstdc++'s std::string (GCC bug 105329);
# clang (the fuzz build) has no such warning and would warn about the unknown option.
function(pneuforce_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter
                         $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
endfunction()

# A stage library: sources under src/, the public header under include/pneuforce/<name>/.
function(pneuforce_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(pneuforce_${name} STATIC ${ARG_SOURCES})
  add_library(pneuforce::${name} ALIAS pneuforce_${name})
  target_include_directories(pneuforce_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(pneuforce_${name} PUBLIC ${ARG_DEPS})
  pneuforce_warnings(pneuforce_${name})
endfunction()
