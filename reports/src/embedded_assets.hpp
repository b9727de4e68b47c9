#pragma once
// The files of reports/assets/, compiled in by cmake/embed_assets.cmake.
#include <string_view>

namespace pneuforce::reports::assets {

std::string_view uplot_js();  // uPlot 1.6.32, MIT (assets/uPlot-LICENSE)
std::string_view uplot_css();
std::string_view report_js();  // draws the charts from #pf-charts and #pf-data
std::string_view report_css();
std::string_view report_error_hook_js();  // records any script error into #pf-status

}  // namespace pneuforce::reports::assets
