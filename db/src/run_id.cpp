#include "run_id.hpp"

#include <cctype>
#include <cstdint>
#include <random>

namespace pneuforce::db {
namespace {
constexpr const char* kAlphabet = "0123456789abcdefghjkmnpqrstvwxyz";
}

std::string new_run_id() {
  static thread_local std::mt19937_64 rng{[] {
    std::random_device device;
    return (static_cast<std::uint64_t>(device()) << 32) ^ device();
  }()};
  std::uint64_t bits = rng();
  std::string id(kRunIdLength, '0');
  for (auto& c : id) {
    c = kAlphabet[bits & 31u];
    bits >>= 5;
  }
  return id;
}

std::string normalize_run_id(const std::string& text) {
  std::string out;
  for (char raw : text) {
    char c = static_cast<char>(std::tolower(static_cast<unsigned char>(raw)));
    if (c == 'i' || c == 'l') c = '1';
    if (c == 'o') c = '0';
    bool known = false;
    for (const char* a = kAlphabet; *a; ++a) known |= *a == c;
    if (!known) return "";
    out += c;
  }
  return out;
}

}  // namespace pneuforce::db
