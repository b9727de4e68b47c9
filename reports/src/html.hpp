#pragma once
// Text that goes into the page: everything from a run (names, notes, artifact text) passes
// through escape_html or script_json, so that no stored text can add markup or end a script.
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace pneuforce::reports {

// & < > " ' as character references: safe in element content and quoted attributes.
std::string escape_html(std::string_view text);
// JSON for a <script type="application/json"> element: < > & become \u escapes (so neither
// "</script>" nor "<!--" can appear), invalid UTF-8 is replaced rather than refused.
std::string script_json(const nlohmann::json& value);
// A number for a table cell: `digits` significant digits, "n/a" when not finite.
std::string format_number(double value, int digits = 4);
// <tr><th>key</th><td>value</td></tr> with both escaped.
std::string key_value_row(std::string_view key, std::string_view value);

}  // namespace pneuforce::reports
