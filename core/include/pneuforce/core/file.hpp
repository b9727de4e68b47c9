#pragma once
// Whole-file reading for the few places that need a file's bytes as a string (artifacts copied
// into the run database, configuration stored next to a run).
#include <string>

namespace pneuforce {

// The file's bytes; a file that cannot be opened or read is an InputError naming it.
std::string read_file(const std::string& path);

}  // namespace pneuforce
