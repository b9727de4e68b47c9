# One benchmark program per bench_*.cpp, linked against every stage library.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source IN LISTS bench_sources)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE pneuforce::sim pneuforce::db pneuforce::identify
    pneuforce::tune pneuforce::rig pneuforce::reports benchmark::benchmark)
  pneuforce_warnings(${name})
endforeach()
