#pragma once
// SIGINT and SIGTERM as a request to stop a run cleanly. The handler only records which
// signal came (async-signal-safe); the loop that owns the run polls stop_requested(), then
// flushes its SampleWriter and marks the run aborted with stop_reason():
//
//   install_stop_handlers();
//   while (running && !stop_requested()) { ...; writer->push(row); }
//   if (stop_requested()) abort_run_on_stop(*store, id, writer.get());
//
// A second signal of the same kind falls through to the default action, so that a user who
// presses Ctrl-C twice always gets the process back.
#include <string>

namespace pneuforce::db {

class SampleWriter;
class Store;

void install_stop_handlers();
bool stop_requested() noexcept;
int stop_signal() noexcept;  // 0 when none came
std::string stop_reason();   // e.g. "interrupted by SIGINT"
void clear_stop_request() noexcept;

// Flushes every pushed sample, then finishes the run as aborted with stop_reason().
void abort_run_on_stop(Store& store, const std::string& run_id, SampleWriter* writer);

}  // namespace pneuforce::db
