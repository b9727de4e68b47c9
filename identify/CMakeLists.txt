add_library(pneuforce_identify INTERFACE)
add_library(pneuforce::identify ALIAS pneuforce_identify)
target_include_directories(pneuforce_identify INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
