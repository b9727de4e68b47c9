#pragma once
// One run of the database for the length of a command: created on construction, then either
// finished with the status the work earned or failed with the message of the exception that
// ended it. Every command stores its run through one of these, so that no error leaves a run
// "running" and every failure is recorded the same way.
#include <exception>
#include <string>

#include "pneuforce/db/store.hpp"

namespace pneuforce::workflow {

class RunScope {
 public:
  RunScope(db::Store& store, const db::NewRun& run);
  // A run neither finished nor failed is marked failed ("ended by an error" when an exception
  // is unwinding, else "not finished"): a scope never leaves a run running.
  ~RunScope();
  RunScope(const RunScope&) = delete;
  RunScope& operator=(const RunScope&) = delete;

  const std::string& id() const { return id_; }
  db::Store& store() { return store_; }
  bool done() const { return done_; }

  void finish(db::RunStatus status, const std::string& reason = "");
  // Marks the run failed with `reason`; never throws (the store's own errors are swallowed:
  // the run is then closed as aborted when the store goes).
  void fail(const std::string& reason) noexcept;

  // Runs `work`; an exception marks the run failed with its message and is rethrown.
  template <class Work>
  decltype(auto) guard(Work&& work) {
    try {
      return work();
    } catch (const std::exception& e) {
      fail(e.what());
      throw;
    } catch (...) {
      fail("unknown error");
      throw;
    }
  }

 private:
  db::Store& store_;
  std::string id_;
  bool done_ = false;
  int exceptions_at_start_;
};

}  // namespace pneuforce::workflow
