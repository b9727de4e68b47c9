// The run database: how fast 1 kHz rig samples stream in through the writer, what one push
// costs the rig loop, how long comparing 100 runs takes, importing a one-minute log, and
// reading, storing and importing a one-hour log through a log profile.
#include <time.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <thread>

#include <benchmark/benchmark.h>

#include "pneuforce/db/log_profile.hpp"
#include "pneuforce/db/run_io.hpp"
#include "pneuforce/db/store.hpp"

namespace {

using namespace pneuforce::db;

const std::vector<std::string> kChannels = {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref"};

std::string fresh_db(const char* name) {
  const auto path = std::filesystem::temp_directory_path() /
                    (std::string("pneuforce-bench-") + name + "-" + std::to_string(getpid()) + ".db");
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + suffix);
  return path.string();
}

// CPU seconds of the whole process (producer and writer thread): on a shared machine the wall
// clock also counts other people's jobs, this does not.
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void remove_db(const std::string& path) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
}

void rig_row(double* row, std::int64_t k) {
  const double t = static_cast<double>(k) * 1e-3;
  row[0] = t;
  row[1] = 0.3 * std::sin(6.0 * t);
  row[2] = -row[1];
  row[3] = 3.2e5 + 4e4 * std::sin(6.0 * t);
  row[4] = 3.0e5 - 4e4 * std::sin(6.0 * t);
  row[5] = 0.045 + 1e-5 * std::sin(t);
  row[6] = 50.0 + 20.0 * std::sin(6.0 * t + 0.1);
  row[7] = 50.0 + 20.0 * std::sin(6.0 * t);
}

// End to end: push every row, then flush; the rate counts rows committed to the file.
void BM_WriterIngest(benchmark::State& state) {
  const std::string path = fresh_db("ingest");
  auto store = Store::open(path);
  const auto rows = state.range(0);
  double row[8];
  double cpu_s = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    const std::string id = store->create_run({RunKind::deployment, "ingest", "{}", {}, ""});
    // A ring that holds the whole batch, so the producer never spins: the figures are the
    // writer thread's (a real rig pushes at 1 kHz and never fills the ring).
    auto writer = store->open_sample_writer(id, kChannels, static_cast<std::size_t>(rows));
    const double cpu_start = process_cpu_s();
    state.ResumeTiming();
    for (std::int64_t k = 0; k < rows; ++k) {
      rig_row(row, k);
      while (!writer->push(row)) std::this_thread::yield();
    }
    writer->flush();
    state.PauseTiming();
    cpu_s += process_cpu_s() - cpu_start;
    if (writer->rows_committed() != static_cast<std::uint64_t>(rows)) state.SkipWithError("rows lost");
    writer.reset();
    store->finish_run(id, RunStatus::finished);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * rows);
  state.counters["rows_per_cpu_s"] = static_cast<double>(state.iterations() * rows) / cpu_s;
  store.reset();
  remove_db(path);
}
BENCHMARK(BM_WriterIngest)->Arg(200000)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(3);

// What the rig loop pays per sample while the writer thread drains in the background.
void BM_WriterPush(benchmark::State& state) {
  const std::string path = fresh_db("push");
  auto store = Store::open(path);
  const std::string id = store->create_run({RunKind::deployment, "push", "{}", {}, ""});
  auto writer = store->open_sample_writer(id, kChannels, 1 << 16);
  double row[8];
  std::int64_t k = 0;
  for (auto _ : state) {
    rig_row(row, k++);
    benchmark::DoNotOptimize(writer->push(row));
  }
  writer.reset();
  store.reset();
  remove_db(path);
}
BENCHMARK(BM_WriterPush);

// 100 runs of mixed kinds, each with a configuration, 16 parameters and 6 scenarios x 8
// metrics, compared side by side.
void BM_Compare100Runs(benchmark::State& state) {
  const std::string path = fresh_db("compare");
  auto store = Store::open(path);
  std::vector<std::string> ids;
  for (int r = 0; r < 100; ++r) {
    NewRun run;
    run.kind = r % 2 ? RunKind::tuning : RunKind::simulation;
    run.name = "run" + std::to_string(r);
    run.config_json = R"({"controller":{"kind":"smfc","lambda":)" + std::to_string(10 + r) +
                      R"(,"phi_n":2.5},"scenarios":["all"],"seed":)" + std::to_string(r) + "}";
    const std::string id = store->create_run(run);
    std::vector<ParameterRecord> params;
    for (int p = 0; p < 16; ++p)
      params.push_back({"p" + std::to_string(p), r * 0.1 + p, 0.0, 100.0, 0.01, p == 3, "SI"});
    store->add_parameters(id, params);
    std::vector<MetricRecord> metrics;
    for (const char* s : {"cycloid", "sine-low", "sine-high", "cycloid-p3", "sine-low-p3", "sine-high-p3"})
      for (const char* m : {"rmse_n", "rmse_pct", "iae_ns", "ise_n2s", "itae_ns2", "max_abs_n", "tv_per_s", "air_g"})
        metrics.push_back({s, m, r * 0.37 + static_cast<double>(std::strlen(m))});
    store->add_metrics(id, metrics);
    store->finish_run(id, RunStatus::finished);
    ids.push_back(id);
  }
  std::size_t rows = 0;
  for (auto _ : state) {
    const auto table = compare_runs(*store, ids);
    rows = table.rows.size();
    benchmark::DoNotOptimize(table.rows.data());
  }
  state.counters["rows"] = static_cast<double>(rows);
  store.reset();
  remove_db(path);
}
BENCHMARK(BM_Compare100Runs)->Unit(benchmark::kMillisecond);

// `pneuforce import` of a one-minute 1 kHz log with the 8 standard channels.
void BM_ImportOneMinuteLog(benchmark::State& state) {
  const std::string path = fresh_db("import");
  const std::string log_path = path + ".csv";
  RigLog log;
  log.set_meta("rig", "bench");
  log.set_meta("sample_period_s", "0.001");
  for (const auto& c : kChannels) log.add_column(c);
  double row[8];
  for (std::int64_t k = 0; k < 60000; ++k) {
    rig_row(row, k);
    for (std::size_t c = 0; c < 8; ++c) log.data[c].push_back(row[c]);
  }
  write_rig_log(log, log_path);
  auto store = Store::open(path);
  for (auto _ : state) benchmark::DoNotOptimize(import_rig_log_file(*store, log_path));
  state.SetItemsProcessed(state.iterations() * 60000);
  store.reset();
  remove_db(path);
  std::filesystem::remove(log_path);
}
BENCHMARK(BM_ImportOneMinuteLog)->Unit(benchmark::kMillisecond);

// A one-hour 1 kHz log as a LabVIEW-style program writes it (';', decimal commas, ms, bar
// gauge, mm, volts, +-50 us of jitter on every timestamp), read through a profile.
const char* const kHourProfile =
    "[file]\ndelimiter = \";\"\ndecimal = \",\"\nskip_lines = 1\n[metadata]\npayload_kg = 0\nsample_period_s = 0.001\n"
    "[channels.t]\ncolumn = \"Time (ms)\"\nunit = \"ms\"\n"
    "[channels.u1]\ncolumn = \"A (V)\"\nunit = \"V\"\ngain = 0.2\noffset = -1\n"
    "[channels.u2]\ncolumn = \"B (V)\"\nunit = \"V\"\ngain = 0.2\noffset = -1\n"
    "[channels.p1]\ncolumn = \"P1 (bar)\"\nunit = \"bar\"\ngauge = true\n"
    "[channels.p2]\ncolumn = \"P2 (bar)\"\nunit = \"bar\"\ngauge = true\n"
    "[channels.x]\ncolumn = \"X (mm)\"\nunit = \"mm\"\n"
    "[channels.f]\ncolumn = \"F (V)\"\nunit = \"V\"\ngain = 100\nsign = -1\n"
    "[channels.f_ref]\ncolumn = \"F ref (N)\"\n";

constexpr std::int64_t kHourRows = 3600 * 1000;

// Written once per process and removed at its end (283 MB).
struct HourFile {
  std::string path;
  ~HourFile() { std::filesystem::remove(path); }
};

std::string hour_log_file() {
  static const HourFile file{[] {
    const std::string p = fresh_db("hour") + ".csv";
    std::string text =
        "\xEF\xBB\xBFLabVIEW Measurement\r\nTime (ms);A (V);B (V);P1 (bar);P2 (bar);X (mm);F (V);F ref (N);Note\r\n";
    text.reserve(static_cast<std::size_t>(kHourRows) * 80);
    std::uint64_t lcg = 18;
    double row[8];
    char line[256];
    for (std::int64_t k = 0; k < kHourRows; ++k) {
      rig_row(row, k);
      lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
      const double jitter_ms = (static_cast<double>(lcg >> 11) / 9007199254740992.0 - 0.5) * 0.1;
      const int n =
          std::snprintf(line, sizeof line, "%.4f;%.6f;%.6f;%.6f;%.6f;%.5f;%.6f;%.3f;ok\r\n", row[0] * 1e3 + jitter_ms,
                        5.0 * row[1] + 5.0, 5.0 * row[2] + 5.0, (row[3] - 101325.0) / 1e5, (row[4] - 101325.0) / 1e5,
                        row[5] * 1e3, -row[6] / 100.0, row[7]);
      for (int i = 0; i < n; ++i) line[i] = line[i] == '.' ? ',' : line[i];
      text.append(line, static_cast<std::size_t>(n));
    }
    std::FILE* f = std::fopen(p.c_str(), "wb");
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
    return p;
  }()};
  return file.path;
}

// Reading alone: parse, convert to SI, check and resample (what identify --profile would do).
void BM_ReadOneHourLogThroughProfile(benchmark::State& state) {
  const LogProfile profile = log_profile_from_string(kHourProfile, "hour.toml");
  const std::string path = hour_log_file();
  for (auto _ : state) {
    const ProfiledLog read = read_profiled_log(path, profile);
    if (read.segments.size() != 1 || read.segments[0].log.rows() != static_cast<std::size_t>(kHourRows))
      state.SkipWithError("rows lost");
    benchmark::DoNotOptimize(read.segments.data());
  }
  state.SetItemsProcessed(state.iterations() * kHourRows);
}
BENCHMARK(BM_ReadOneHourLogThroughProfile)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1)->Repetitions(5);

// Storing alone: the one-hour log, already read, as one run in a fresh database (channels,
// metadata and 3.6 M rows of 8 channels in one transaction), as import_log_file does it.
void BM_StoreOneHourLog(benchmark::State& state) {
  const LogProfile profile = log_profile_from_string(kHourProfile, "hour.toml");
  const ProfiledLog read = read_profiled_log(hour_log_file(), profile);
  const RigLog& log = read.segments.at(0).log;
  for (auto _ : state) {
    state.PauseTiming();
    const std::string path = fresh_db("hour-store");
    auto store = Store::open(path);
    state.ResumeTiming();
    const std::string id = store->import_rig_log(log, {RunKind::experiment, "hour", "{}", {}, ""});
    state.PauseTiming();
    if (store->sample_count(id) != kHourRows) state.SkipWithError("rows lost");
    store.reset();
    remove_db(path);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * kHourRows);
}
BENCHMARK(BM_StoreOneHourLog)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1)->Repetitions(5);

// `pneuforce import --profile` of the same file: reading plus storing the run (samples in one
// transaction, the metrics, the raw timestamps as an artifact) in a fresh database.
void BM_ImportOneHourLogThroughProfile(benchmark::State& state) {
  const LogProfile profile = log_profile_from_string(kHourProfile, "hour.toml");
  const std::string log_path = hour_log_file();
  for (auto _ : state) {
    state.PauseTiming();
    const std::string path = fresh_db("hour-import");
    auto store = Store::open(path);
    state.ResumeTiming();
    const auto runs = import_log_file(*store, log_path, &profile);
    state.PauseTiming();
    if (runs.size() != 1 || runs[0].rows != static_cast<std::size_t>(kHourRows)) state.SkipWithError("rows lost");
    store.reset();
    remove_db(path);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * kHourRows);
}
BENCHMARK(BM_ImportOneHourLogThroughProfile)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(5);

}  // namespace

BENCHMARK_MAIN();
