add_library(pneuforce_reports INTERFACE)
add_library(pneuforce::reports ALIAS pneuforce_reports)
target_include_directories(pneuforce_reports INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
