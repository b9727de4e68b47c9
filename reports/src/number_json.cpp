#include "number_json.hpp"

#include <charconv>
#include <cmath>

namespace pneuforce::reports {

void append_json_numbers(std::string& out, const std::vector<double>& values, std::size_t stride,
                         int significant_digits) {
  if (stride == 0) stride = 1;
  out.reserve(out.size() + 2 + values.size() / stride * (significant_digits + 3));
  out += '[';
  char buf[64];
  for (std::size_t i = 0; i < values.size(); i += stride) {
    if (i != 0) out += ',';
    const double v = values[i];
    if (!std::isfinite(v)) {
      out += "null";
      continue;
    }
    auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, significant_digits);
    if (ec != std::errc()) {
      out += "null";
      continue;
    }
    out.append(buf, end);
  }
  out += ']';
}

}  // namespace pneuforce::reports
