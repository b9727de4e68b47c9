#pragma once
// What every fuzz target checks: a loader either returns a value or throws InputError with a
// one-line message; anything else (another exception, a crash, a sanitizer report, a value
// that does not survive its own writer) aborts, which libFuzzer and the replay both report.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>

#include "pneuforce/core/error.hpp"

namespace pneuforce::fuzz {

[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz: %s\n", what.c_str());
  std::abort();
}

inline void check(bool ok, const std::string& what) {
  if (!ok) fail(what);
}

// Runs `load` on the input; true when it returned, false when it refused the input properly.
template <class Load>
bool loads_or_refuses(Load&& load) {
  try {
    load();
    return true;
  } catch (const InputError& e) {
    const std::string_view message = e.what();
    check(!message.empty(), "InputError with an empty message");
    check(message.find('\n') == std::string_view::npos, "InputError message spans lines: " + std::string(message));
    return false;
  } catch (const std::exception& e) {
    fail(std::string("escaped exception that is not an InputError: ") + e.what());
  }
}

inline std::string_view as_text(const unsigned char* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace pneuforce::fuzz
