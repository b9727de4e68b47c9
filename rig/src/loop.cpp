#include "pneuforce/rig/loop.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <ctime>
#include <stdexcept>

namespace pneuforce::rig {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr int kBaseColumns = 8;       // t,u1,u2,p1,p2,x,f,f_ref
constexpr int kMaxColumns = 32;

std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

// Sleeps to an absolute deadline; a signal ends the sleep early only when it asks to stop.
void sleep_until(std::int64_t deadline_ns, int (*stop_signal)() noexcept) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1000000000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    if (stop_signal && stop_signal() != 0) return;
  }
}

// Touches the stack the loop will use, so that its pages are mapped (and locked) up front.
void prefault_stack() noexcept {
  volatile char buffer[64 * 1024];
  std::memset(const_cast<char*>(buffer), 0, sizeof buffer);
}

// Smooth 0 -> 1 with zero slope at both ends, and its derivative.
double blend(double s) { return 0.5 - 0.5 * std::cos(kPi * s); }
double blend_slope(double s) { return 0.5 * kPi * std::sin(kPi * s); }

// The reference of a run: ramp in, the scenario, ramp out (times from activation).
class ReferencePlan {
 public:
  ReferencePlan(const sim::Scenario& scenario, const LoopOptions& o) : scenario_(scenario), o_(o) {}
  void set_start_force(double f) { start_f_ = f; }
  double total_s() const { return o_.ramp_in_s + scenario_.duration_s + o_.ramp_out_s; }

  controller::Reference at(double t, Phase* phase, double* t_scenario) const {
    const double ts = t - o_.ramp_in_s;
    *t_scenario = ts;
    if (ts < 0.0) {
      *phase = Phase::ramp_in;
      return ramp(start_f_, scenario_.at(0.0).f, t / o_.ramp_in_s, o_.ramp_in_s);
    }
    if (ts < scenario_.duration_s) {
      *phase = Phase::scenario;
      return scenario_.at(ts);
    }
    *phase = Phase::ramp_out;
    const double s = o_.ramp_out_s > 0.0 ? (ts - scenario_.duration_s) / o_.ramp_out_s : 1.0;
    return ramp(scenario_.at(scenario_.duration_s).f, start_f_, s, o_.ramp_out_s);
  }

 private:
  static controller::Reference ramp(double from, double to, double s, double length_s) {
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    controller::Reference r;
    r.f = from + (to - from) * blend(s);
    r.df = length_s > 0.0 ? (to - from) * blend_slope(s) / length_s : 0.0;
    r.has_derivatives = true;
    return r;
  }
  const sim::Scenario& scenario_;
  const LoopOptions& o_;
  double start_f_ = 0.0;
};

// Fills one recorded row in sample_columns() order.
int fill_row(double* row, const RigSample& s, const RigCommand& u, double f_ref, Phase phase,
             bool with_supply, const controller::Internals* in) {
  const double base[kBaseColumns] = {s.t, u.u1, u.u2, s.p1, s.p2, s.x, s.f, f_ref};
  int n = 0;
  for (double v : base) row[n++] = v;
  if (with_supply) row[n++] = s.ps;
  row[n++] = static_cast<double>(static_cast<int>(phase));
  const controller::Internals zero{};
  const controller::Internals& i = in ? *in : zero;
  const double internals[] = {i.f_filt, i.df, i.idf, i.s, i.c1, i.alpha1[0], i.alpha2[0], i.lambda[0],
                              i.alpha1[1], i.alpha2[1], i.lambda[1]};
  for (double v : internals) row[n++] = v;
  return n;
}

Trip signal_trip(int signal_number) { return signal_number == SIGINT ? Trip::sigint : Trip::sigterm; }
}  // namespace

const char* pace_name(Pace pace) { return pace == Pace::fast ? "fast" : "realtime"; }

std::optional<Pace> pace_from_string(const std::string& text) {
  if (text == "realtime") return Pace::realtime;
  if (text == "fast") return Pace::fast;
  return std::nullopt;
}

bool LoopOptions::IsValid(std::string* error) const {
  auto refuse = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (!(period_s >= 1.0e-4 && period_s <= 0.1)) return refuse("period_s: must be in [1e-4, 0.1] s");
  if (!(ramp_in_s >= 0.0 && ramp_out_s >= 0.0)) return refuse("ramp_in_s/ramp_out_s: must be >= 0");
  if (!(std::abs(safe.u1) <= 1.0 && std::abs(safe.u2) <= 1.0)) return refuse("safe: commands must be in [-1, 1]");
  return true;
}

std::vector<std::string> sample_columns(bool with_supply) {
  std::vector<std::string> c = {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref"};
  if (with_supply) c.emplace_back("ps");
  for (const char* name : {"phase", "f_filt", "df", "idf", "s", "c1", "alpha1_1", "alpha2_1", "lambda_1",
                           "alpha1_2", "alpha2_2", "lambda_2"})
    c.emplace_back(name);
  return c;
}

namespace {
// One run of the loop; members are the state that lives across periods.
class LoopRun {
 public:
  LoopRun(LoopIo io, const sim::Scenario& scenario, const LoopOptions& o)
      : io_(io), o_(o), plan_(scenario, o), metrics_(o.period_s), with_supply_(io.backend.measures_supply()) {}

  LoopResult run();

 private:
  // One period; false when the run ends (normally or tripped).
  bool period(long long k, std::int64_t wake_ns, std::int64_t deadline_ns, long long* next_k);
  // Reads and checks the sensors (and polls the stop flag).
  TripEvent sense(long long k, double t, RigSample* s, bool* normal_end);
  // Computes, limits and writes this period's command; the safe one when `stop` or on a trip.
  TripEvent actuate(long long k, const RigSample& s, const controller::Reference& ref, bool stop, RigCommand* cmd);
  TripEvent control(long long k, const RigSample& s, const controller::Reference& ref, RigCommand* cmd);
  // Compute time and overrun of the period; returns the next period to run.
  long long schedule(long long k, std::int64_t wake_ns, std::int64_t deadline_ns);
  void record(const RigSample& s, const RigCommand& cmd, const controller::Reference& ref, Phase phase, double ts,
              bool tripped);
  bool go_safe(double t_s) noexcept;
  void finish_safe(bool end_written, bool deactivated);
  void finish_overrun(bool overrun);

  LoopIo io_;
  const LoopOptions& o_;
  ReferencePlan plan_;
  sim::MetricsAccumulator metrics_;
  bool with_supply_;
  LoopResult result_;
  std::int64_t start_ns_ = 0, period_ns_ = 0;
  long long total_ = 0;  // periods on the run's grid
  int consecutive_overruns_ = 0;
  double air_at_scenario_start_kg_ = std::nan(""), air_at_scenario_end_kg_ = std::nan("");
  double row_[kMaxColumns] = {};
};

bool LoopRun::go_safe(double t_s) noexcept {
  result_.last_written = o_.safe;
  return io_.backend.write(t_s, o_.safe) != IoStatus::error;
}

// After deactivate(): a safe write that failed at the end of the run or at deactivation is a
// write-error of the run (an aborted run keeps its first reason and gets this one appended).
void LoopRun::finish_safe(bool end_written, bool deactivated) {
  result_.valves_safe = deactivated;
  if (end_written && deactivated) return;
  const std::string what = deactivated
      ? std::string("the safe values could not be written at the end of the run (they were at deactivation)")
      : std::string("the safe values could not be written at deactivation: the valves may be where the last command left them");
  const char* error = io_.backend.last_error();
  const std::string why = what + (error && *error ? std::string(": ") + error : std::string());
  if (!result_.aborted) {
    result_.aborted = true;
    result_.trip = TripEvent{Trip::write_error, 0, 0.0, 0.0, result_.end_t_s};
    result_.reason = std::string(trip_name(Trip::write_error)) + ": " + why;
  } else {
    result_.reason += "; then " + why;
  }
}

TripEvent LoopRun::control(long long k, const RigSample& s, const controller::Reference& ref, RigCommand* cmd) {
  const controller::Measurement m{s.t, s.f, s.p1, s.p2, s.x};
  if (k == 0) io_.controller->reset(m, ref);
  const controller::Command c = io_.controller->step(m, ref);
  *cmd = RigCommand{c.u1, c.u2};
  return io_.supervisor.limit_command(cmd, s.t);
}

TripEvent LoopRun::sense(long long k, double t, RigSample* s, bool* normal_end) {
  TripEvent trip;
  const IoStatus read = io_.backend.read(t, s);
  if (read == IoStatus::error) {
    // What the row records for a failed read: no value, rather than a stale or zero one.
    s->t = t;
    s->f = s->p1 = s->p2 = s->x = s->ps = std::nan("");
    trip = TripEvent{Trip::read_error, 0, 0.0, 0.0, t};
  }
  *normal_end = read == IoStatus::deactivate;
  if (!trip && io_.stop_signal) {
    if (const int sig = io_.stop_signal()) trip = TripEvent{signal_trip(sig), 0, static_cast<double>(sig), 0.0, t};
  }
  if (!trip && !*normal_end) trip = io_.supervisor.check_sample(*s);
  if (k == 0) {
    result_.start_force_n = s->f;
    plan_.set_start_force(std::isfinite(s->f) ? s->f : 0.0);
  }
  return trip;
}

TripEvent LoopRun::actuate(long long k, const RigSample& s, const controller::Reference& ref, bool stop, RigCommand* cmd) {
  const double t = s.t;
  TripEvent trip;
  *cmd = o_.safe;
  if (!stop && !o_.dry_run) {
    try {
      trip = control(k, s, ref, cmd);
    } catch (...) {
      trip = TripEvent{Trip::exception, 0, 0.0, 0.0, t};
    }
    if (trip) *cmd = o_.safe;
  }
  if (io_.backend.write(t, *cmd) == IoStatus::error && !stop && !trip) {
    trip = TripEvent{Trip::write_error, 0, 0.0, 0.0, t};
    *cmd = o_.safe;
    io_.backend.write(t, *cmd);  // one more attempt; deactivate() follows
  }
  result_.last_written = *cmd;
  if (!stop && !trip && !o_.dry_run) {
    trip = io_.supervisor.check_valves(s, *cmd);
    if (trip) {
      go_safe(t);
      *cmd = o_.safe;
    }
  }
  return trip;
}

long long LoopRun::schedule(long long k, std::int64_t wake_ns, std::int64_t deadline_ns) {
  const std::int64_t end_ns = now_ns();
  result_.timing.compute.add(1e-9 * static_cast<double>(end_ns - wake_ns));
  long long next_k = k + 1;
  bool overrun;
  if (o_.pace == Pace::realtime) {
    overrun = end_ns > deadline_ns + period_ns_;
    // The next deadline still ahead: missed periods are skipped, not run back to back.
    if (overrun) next_k = (end_ns - start_ns_) / period_ns_ + 1;
    result_.timing.missed_periods += std::min(next_k, total_) - (k + 1);
  } else {
    overrun = end_ns - wake_ns > period_ns_;
  }
  finish_overrun(overrun);
  return next_k;
}

void LoopRun::record(const RigSample& s, const RigCommand& cmd, const controller::Reference& ref, Phase phase,
                     double ts, bool tripped) {
  if (io_.sink) {
    fill_row(row_, s, cmd, ref.f, phase, with_supply_, o_.dry_run ? nullptr : &io_.controller->internals());
    if (io_.sink->push(row_)) ++result_.samples_pushed;
    else ++result_.samples_dropped;
  }
  if (phase == Phase::scenario && !tripped) {
    if (std::isnan(air_at_scenario_start_kg_)) air_at_scenario_start_kg_ = io_.backend.air_used_kg();
    air_at_scenario_end_kg_ = io_.backend.air_used_kg();
    metrics_.add(ts, ref.f, std::isfinite(s.f_true) ? s.f_true : s.f, cmd.u1, cmd.u2);
  }
  ++result_.timing.periods;
  result_.end_t_s = s.t;
}

bool LoopRun::period(long long k, std::int64_t wake_ns, std::int64_t deadline_ns, long long* next_k) {
  const double t = static_cast<double>(k) * o_.period_s;
  RigSample s;
  bool normal_end = false;
  TripEvent trip = sense(k, t, &s, &normal_end);
  Phase phase;
  double ts;
  const controller::Reference ref = plan_.at(t, &phase, &ts);
  RigCommand cmd;
  if (TripEvent late = actuate(k, s, ref, trip || normal_end, &cmd); !trip) trip = late;
  *next_k = schedule(k, wake_ns, deadline_ns);
  if (!trip) {
    trip = io_.supervisor.check_overruns(consecutive_overruns_, t);
    if (trip) {
      go_safe(t);
      cmd = o_.safe;
    }
  }
  record(s, cmd, ref, phase, ts, static_cast<bool>(trip));
  if (trip) {
    result_.aborted = true;
    result_.trip = trip;
    return false;
  }
  return !normal_end;
}

void LoopRun::finish_overrun(bool overrun) {
  if (overrun) {
    ++result_.timing.overruns;
    ++consecutive_overruns_;
    if (consecutive_overruns_ > result_.timing.longest_overrun_run) result_.timing.longest_overrun_run = consecutive_overruns_;
  } else {
    consecutive_overruns_ = 0;
  }
}

LoopResult LoopRun::run() {
  period_ns_ = static_cast<std::int64_t>(std::llround(o_.period_s * 1e9));
  total_ = static_cast<long long>(std::llround(plan_.total_s() / o_.period_s));
  io_.backend.activate();
  io_.supervisor.reset(o_.safe);
  prefault_stack();
  start_ns_ = now_ns() + period_ns_;
  long long k = 0;
  while (k < total_) {
    const std::int64_t deadline = start_ns_ + k * period_ns_;
    if (o_.pace == Pace::realtime) sleep_until(deadline, io_.stop_signal);
    const std::int64_t wake = now_ns();
    if (o_.pace == Pace::realtime) result_.timing.wake_latency.add(1e-9 * static_cast<double>(wake - deadline));
    long long next = k + 1;
    if (!period(k, wake, deadline, &next)) break;
    k = next;
  }
  const bool end_written = result_.aborted || go_safe(result_.end_t_s);
  const bool deactivated = io_.backend.deactivate();
  const double air = air_at_scenario_end_kg_ - air_at_scenario_start_kg_;
  result_.metrics = metrics_.finish(std::isfinite(air) ? air : std::nan(""));
  result_.scenario_periods = metrics_.samples();
  if (result_.aborted) result_.reason = describe(result_.trip, io_.backend.last_error());
  finish_safe(end_written, deactivated);
  return result_;
}
}  // namespace

LoopResult run_loop(LoopIo io, const sim::Scenario& scenario, const LoopOptions& options) {
  if (!options.dry_run && !io.controller) throw std::invalid_argument("run_loop: a controller is needed unless dry_run");
  LoopRun run(io, scenario, options);
  return run.run();
}

}  // namespace pneuforce::rig
