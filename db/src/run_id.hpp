#pragma once
// Run ids: 8 characters of Crockford base32 (no i, l, o, u) from 40 random bits. Short enough
// to type, and 1e12 values make a collision in a file of a million runs a one-in-a-million
// event, which create_run retries anyway.
#include <string>

namespace pneuforce::db {

inline constexpr int kRunIdLength = 8;
std::string new_run_id();
// Lower case, with the look-alikes Crockford allows (I, L -> 1; O -> 0) folded; "" if the
// text holds a character that can never appear in an id.
std::string normalize_run_id(const std::string& text);

}  // namespace pneuforce::db
