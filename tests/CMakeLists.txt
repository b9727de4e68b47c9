# Tests mirror the modules: tests/<module>/*.cpp builds test_<module>, linked to that module only,
# so that a change in one stage rebuilds one test binary.
add_library(pneuforce_test_support STATIC support/alloc_counter.cpp support/browser.cpp)
target_include_directories(pneuforce_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(pneuforce_test_support PUBLIC GTest::gtest)

# The stand-in comedilib (support/fake_comedi/fake_comedi.h): the comedilib calls of
# rig/src/comedi_backend.cpp over a card a test scripts. test_rig links it ahead of the rig
# library (and so of libcomedi), so the dynamic linker binds the unchanged backend to it.
add_library(pneuforce_fake_comedi SHARED support/fake_comedi/fake_comedi.cpp)
target_include_directories(pneuforce_fake_comedi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support/fake_comedi
                           ${COMEDI_INCLUDE_DIRS})
pneuforce_warnings(pneuforce_fake_comedi)

set(PNEUFORCE_TEST_MODULES core plant controller sim db identify tune rig reports workflow app property ingest)
foreach(module IN LISTS PNEUFORCE_TEST_MODULES)
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT test_sources)
    continue()
  endif()
  add_executable(test_${module} ${test_sources})
  if(module STREQUAL "rig")
    target_link_libraries(test_${module} PRIVATE pneuforce_fake_comedi)  # first: ahead of libcomedi
  endif()
  if(module STREQUAL "property")
    # Property tests cut across stages: random plants, random controllers.
    target_link_libraries(test_${module} PRIVATE pneuforce::sim pneuforce::db)
  elseif(module STREQUAL "ingest")
    # Logs from other tools through db/ into identify/ (issue 18's bars).
    target_link_libraries(test_${module} PRIVATE pneuforce::identify)
  elseif(module STREQUAL "app")
    target_link_libraries(test_${module} PRIVATE pneuforce::db pneuforce::sim)
    add_dependencies(test_${module} pneuforce)
    target_compile_definitions(test_${module} PRIVATE PNEUFORCE_BIN="$<TARGET_FILE:pneuforce>")
  else()
    target_link_libraries(test_${module} PRIVATE pneuforce::${module})
  endif()
  target_link_libraries(test_${module} PRIVATE pneuforce_test_support GTest::gtest_main GTest::gmock)
  target_compile_definitions(test_${module} PRIVATE
    PNEUFORCE_SOURCE_DIR="${CMAKE_SOURCE_DIR}" PNEUFORCE_SPEC_DIR="${CMAKE_SOURCE_DIR}/../shared/spec")
  pneuforce_warnings(test_${module})
  set(labels ${module})
  if(module STREQUAL "ingest")
    # Three identifications: minutes under ASan, so the sanitizer suite leaves these out (the
    # db code they run is in test_db, which it runs).
    list(APPEND labels long no_asan)
  endif()
  gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS "${labels}")
endforeach()
