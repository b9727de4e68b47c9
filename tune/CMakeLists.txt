add_library(pneuforce_tune INTERFACE)
add_library(pneuforce::tune ALIAS pneuforce_tune)
target_include_directories(pneuforce_tune INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
