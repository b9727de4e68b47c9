#include "pneuforce/workflow/run_scope.hpp"

namespace pneuforce::workflow {

RunScope::RunScope(db::Store& store, const db::NewRun& run)
    : store_(store), id_(store.create_run(run)), exceptions_at_start_(std::uncaught_exceptions()) {}

RunScope::~RunScope() {
  if (!done_) fail(std::uncaught_exceptions() > exceptions_at_start_ ? "ended by an error" : "not finished");
}

void RunScope::finish(db::RunStatus status, const std::string& reason) {
  store_.finish_run(id_, status, reason);
  done_ = true;
}

void RunScope::fail(const std::string& reason) noexcept {
  if (done_) return;
  done_ = true;
  try {
    store_.finish_run(id_, db::RunStatus::failed, reason);
  } catch (...) {
    // The store marks a run it created aborted when it is destroyed.
  }
}

}  // namespace pneuforce::workflow
