add_library(pneuforce_rig INTERFACE)
add_library(pneuforce::rig ALIAS pneuforce_rig)
target_include_directories(pneuforce_rig INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
