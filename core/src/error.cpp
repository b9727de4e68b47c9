#include "pneuforce/core/error.hpp"

namespace pneuforce {

std::string located(const std::string& file, int line, int column, const std::string& message) {
  std::string out = file.empty() ? std::string("<input>") : file;
  if (line > 0) {
    out += ":" + std::to_string(line);
    if (column > 0) out += ":" + std::to_string(column);
  }
  return out + ": " + message;
}

}  // namespace pneuforce
