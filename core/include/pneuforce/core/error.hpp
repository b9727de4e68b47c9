#pragma once
// The one exception type for bad input: files, options and configuration. Its message is the
// single line a user sees, and it always names where the fault is (file, line, column or key)
// and what was expected there.
#include <stdexcept>
#include <string>

namespace pneuforce {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// "FILE:LINE:COLUMN: MESSAGE" with the parts that are known (line or column 0 = unknown).
std::string located(const std::string& file, int line, int column, const std::string& message);

}  // namespace pneuforce
