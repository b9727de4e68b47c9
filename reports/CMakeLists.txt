# Self-contained HTML reports. uPlot (MIT, reports/assets/uPlot-LICENSE) and the page's own
# script and style are compiled into the library, so a report never looks up a file at run time.
set(report_assets
  uplot_js=${CMAKE_CURRENT_SOURCE_DIR}/assets/uPlot.iife.min.js
  uplot_css=${CMAKE_CURRENT_SOURCE_DIR}/assets/uPlot.min.css
  report_js=${CMAKE_CURRENT_SOURCE_DIR}/assets/report.js
  report_css=${CMAKE_CURRENT_SOURCE_DIR}/assets/report.css
  report_error_hook_js=${CMAKE_CURRENT_SOURCE_DIR}/assets/error_hook.js)
set(asset_files)
foreach(entry IN LISTS report_assets)
  string(REGEX REPLACE "^[^=]*=" "" asset_path "${entry}")
  list(APPEND asset_files ${asset_path})
endforeach()
set(embedded_cpp ${CMAKE_CURRENT_BINARY_DIR}/embedded_assets.cpp)
add_custom_command(
  OUTPUT ${embedded_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${embedded_cpp} "-DASSETS=${report_assets}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_assets.cmake
  DEPENDS ${asset_files} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_assets.cmake
  COMMENT "Embedding the report assets (uPlot, report.js, report.css)"
  VERBATIM)

pneuforce_library(reports
  SOURCES src/page.cpp src/html.cpp src/number_json.cpp src/run_sections.cpp
          src/timeseries_section.cpp src/identification_section.cpp src/tuning_section.cpp
          src/fuzzy_systems.cpp src/comparison_section.cpp src/report.cpp src/store_reader.cpp
          src/decimate.cpp src/summary.cpp src/summary_section.cpp
          ${embedded_cpp}
  DEPS pneuforce::db pneuforce::controller nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
target_include_directories(pneuforce_reports PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
