#include "pneuforce/db/stop_signal.hpp"

#include <signal.h>  // NOLINT(modernize-deprecated-headers): POSIX sigaction, not in <csignal>

#include <csignal>
#include <cstring>

#include "pneuforce/db/store.hpp"

namespace pneuforce::db {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int signal_number) {
  if (g_signal == signal_number) {
    ::signal(signal_number, SIG_DFL);
    ::raise(signal_number);
    return;
  }
  g_signal = signal_number;
}

}  // namespace

void install_stop_handlers() {
  struct sigaction action;
  std::memset(&action, 0, sizeof action);
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // blocking calls resume; the loop polls the flag
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool stop_requested() noexcept { return g_signal != 0; }
int stop_signal() noexcept { return g_signal; }
void clear_stop_request() noexcept { g_signal = 0; }

std::string stop_reason() {
  switch (g_signal) {
    case 0:
      return "";
    case SIGINT:
      return "interrupted by SIGINT";
    case SIGTERM:
      return "terminated by SIGTERM";
    default:
      return "stopped by signal " + std::to_string(static_cast<int>(g_signal));
  }
}

void abort_run_on_stop(Store& store, const std::string& run_id, SampleWriter* writer) {
  if (writer) writer->flush();
  const std::string reason = stop_reason();
  store.finish_run(run_id, RunStatus::aborted, reason.empty() ? std::string("stopped") : reason);
}

}  // namespace pneuforce::db
