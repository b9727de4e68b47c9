#pragma once
// The schema and its migrations, keyed by PRAGMA user_version (docs/schema.md).
#include "sqlite.hpp"

namespace pneuforce::db {

inline constexpr int kSchemaVersion = 2;
// PRAGMA application_id of a pneuforce run database ("pnfr").
inline constexpr int kApplicationId = 0x706E6672;

// Refuses, without writing a byte, a file that is not a SQLite database, belongs to another
// application, or has a newer schema than this build; then brings an older one up to date.
void check_and_migrate(sql::Connection& db);

}  // namespace pneuforce::db
