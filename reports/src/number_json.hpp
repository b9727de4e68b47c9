#pragma once
// Long numeric series as compact JSON arrays: a 10 s trace at 1 kHz is 10,001 numbers per
// column, so the page writes them with to_chars at a fixed number of significant digits
// rather than through a JSON library's shortest round-trip form.
#include <cstddef>
#include <string>
#include <vector>

namespace pneuforce::reports {

// Appends [v0,v1,...] taking every `stride`-th value; non-finite values become null (a gap).
void append_json_numbers(std::string& out, const std::vector<double>& values, std::size_t stride,
                         int significant_digits);

}  // namespace pneuforce::reports
