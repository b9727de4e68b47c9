#pragma once
// MATLAB .mat files through libmatio: v5 (what MATLAB writes by default, zlib compressed) and
// v7.3 (HDF5). Reading goes through a log profile (log_profile.hpp, format = "mat");
// LogProfile::native_mat() reads what write_mat_log writes.
#include <string>

#include "pneuforce/db/rig_log.hpp"

namespace pneuforce::db {

enum class MatVersion { v5, v73 };

// Every column of the log as a double column vector named after it (t, u1, u2, p1, p2, x, f,
// and any extra column whose name is a MATLAB identifier; others get one: letters, digits
// and '_' kept, the rest '_'), and the metadata as a 1x1 struct `meta` of char fields. Values
// are written as IEEE doubles, so they read back bit for bit. Written beside the target and
// renamed into place.
void write_mat_log(const RigLog& log, const std::string& path, MatVersion version = MatVersion::v5);

// A name MATLAB accepts as a variable or field: [A-Za-z][A-Za-z0-9_]{0,62}.
std::string matlab_identifier(const std::string& name);

}  // namespace pneuforce::db
