// The rig-log reader (db/rig_log.hpp) on arbitrary bytes. An accepted log must be consistent
// (every column as long as the others, every value finite) and must read back unchanged from
// what the writer makes of it.
#include <cmath>
#include <cstdint>

#include "fuzz_support.hpp"
#include "pneuforce/db/rig_log.hpp"

using namespace pneuforce;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  db::RigLog log;
  if (!fuzz::loads_or_refuses([&] { log = db::rig_log_from_string(fuzz::as_text(data, size), "fuzz.log"); })) return 0;
  fuzz::check(log.columns.size() == log.data.size(), "columns and data disagree");
  for (const auto& column : log.data) {
    fuzz::check(column.size() == log.rows(), "ragged columns");
    for (double v : column) fuzz::check(std::isfinite(v), "a non-finite value was accepted");
  }
  for (const char* required : {"t", "u1", "u2", "p1", "p2", "x", "f"})
    fuzz::check(log.column_index(required).has_value(), std::string("accepted without column ") + required);
  const std::string text = db::rig_log_to_string(log);
  db::RigLog again;
  fuzz::check(fuzz::loads_or_refuses([&] { again = db::rig_log_from_string(text, "rewritten.log"); }),
              "the writer's output of an accepted log is refused");
  fuzz::check(again.columns == log.columns, "columns change through write and read");
  fuzz::check(again.data == log.data, "values change through write and read");
  fuzz::check(again.metadata == log.metadata, "metadata changes through write and read");
  return 0;
}
