// Issue 18's bars on a short simulated log: the log rewritten as other tools write it (BOM,
// CRLF, bar gauge, mm, ms, +-50 us jitter, plain CSV) and as a .mat file imports through the
// documented profiles to the clean samples (within what resampling is known to change), and
// identifies to the clean log's parameters within their 95 % intervals.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <gtest/gtest.h>

#include "pneuforce/db/log_profile.hpp"
#include "pneuforce/identify/experiment.hpp"
#include "pneuforce/identify/identify.hpp"
#include "rewritten_log.hpp"

namespace pneuforce {
namespace {

const std::string kExamples = std::string(PNEUFORCE_SOURCE_DIR) + "/docs/examples/";

// The clean log: 3 s of the multisine design with the 2 kg payload of the examples' profiles.
const db::RigLog& clean_log() {
  static const db::RigLog log = [] {
    identify::ExperimentOptions o;
    o.design = "multisine";
    o.duration_s = 3.0;
    o.payload_kg = 2.0;
    o.seed = 18;
    identify::ExperimentResult r = identify::run_experiment(o);
    if (!r.ok) throw std::runtime_error(r.failure);
    return r.log;
  }();
  return log;
}

std::string temp_file(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("pneuforce-ingest-" + std::to_string(::getpid()) + "-" + name)).string();
}

db::ProfiledLog import_rewritten_csv(db::HeldResample commands = db::HeldResample::per_row) {
  const std::string path = temp_file("labview.csv");
  {
    std::ofstream out(path, std::ios::binary);
    out << ingest_test::labview_rewrite(clean_log(), 50e-6, 7);
  }
  db::LogProfile profile = db::load_log_profile(kExamples + "labview-bench2.toml");
  profile.commands = commands;
  db::ProfiledLog read = db::read_profiled_log(path, profile);
  std::filesystem::remove(path);
  return read;
}

db::RigLog import_mat(mat_ft version) {
  const std::string path = temp_file(version == MAT_FT_MAT73 ? "v73.mat" : "v5.mat");
  EXPECT_TRUE(ingest_test::write_bench3_mat(clean_log(), path, version));
  db::ProfiledLog read = db::read_profiled_log(path, db::load_log_profile(kExamples + "bench3-mat.toml"));
  std::filesystem::remove(path);
  EXPECT_EQ(read.segments.size(), 1u);
  return read.segments.at(0).log;
}

double max_step(const std::vector<double>& y) {
  double m = 0.0;
  for (std::size_t k = 1; k < y.size(); ++k) m = std::max(m, std::abs(y[k] - y[k - 1]));
  return m;
}

TEST(IngestRewritten, TheLabviewRewriteImportsToTheCleanSamples) {
  const db::ProfiledLog read = import_rewritten_csv();
  ASSERT_EQ(read.segments.size(), 1u);
  const db::ProfiledSegment& seg = read.segments[0];
  const db::RigLog& got = seg.log;
  const db::RigLog& clean = clean_log();
  std::cout << seg.timing.BriefReport() << "\n";
  // The jitter as generated: steps are differences of two uniform +-50 us errors.
  EXPECT_TRUE(seg.timing.resampled);
  EXPECT_NEAR(seg.timing.mean_step_s, 1e-3, 1e-7);
  EXPECT_NEAR(seg.timing.std_step_s, 50e-6 * std::sqrt(2.0 / 3.0), 5e-6);
  EXPECT_LE(std::abs(seg.timing.worst_step_s - 1e-3), 100e-6);
  EXPECT_GE(std::abs(seg.timing.worst_step_s - 1e-3), 80e-6);
  ASSERT_EQ(got.rows(), clean.rows());
  // Each grid row is interpolated between two rows whose timestamps are at most 50 us off, on a
  // grid whose origin is fitted to within a few us: a value moves by at most that share
  // (55 us / 0.9 ms) of the largest step between rows, plus the rounding of the printed numbers.
  EXPECT_EQ(got.column("u1").size(), clean.rows());
  for (const char* c : {"u1", "u2"})  // per row: each row's command, through 5 V + 5 V/unit and back
    for (std::size_t k = 0; k < clean.rows(); ++k) ASSERT_NEAR(got.column(c)[k], clean.column(c)[k], 1e-8) << c << " " << k;
  for (const char* c : {"p1", "p2", "x", "f"}) {
    const auto& a = got.column(c);
    const auto& b = clean.column(c);
    const double tolerance = max_step(b) * 55.0 / 900.0 + 1e-6 * (std::abs(b.front()) + 1.0);
    double worst = 0.0;
    for (std::size_t k = 0; k < got.rows(); ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
    EXPECT_LE(worst, tolerance) << c;
    EXPECT_GT(worst, 0.0) << c << ": the jitter should have moved something";
    std::cout << c << ": worst difference to the clean log " << worst << " (tolerance " << tolerance << ")\n";
  }
  for (std::size_t k = 0; k < got.rows(); ++k) ASSERT_NEAR(got.column("t")[k], got.column("t")[0] + 1e-3 * static_cast<double>(k), 1e-12);
  for (const auto& c : seg.timing.changes) {
    // The rows were read at the jittered times: resampling moved each measured value by about
    // slope * jitter, and that brought it back near the clean value at the grid time.
    const auto& a = got.column(c.channel);
    const auto& b = clean.column(c.channel);
    double worst = 0.0;
    for (std::size_t k = 0; k < got.rows(); ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
    EXPECT_LT(worst, 0.5 * c.change_max) << c.channel << ": resampling should bring the values nearer the clean log";
  }
}

TEST(IngestRewritten, TheMatFilesOfTheSameLogImportExactly) {
  for (const auto version : {MAT_FT_MAT5, MAT_FT_MAT73}) {
    const db::RigLog got = import_mat(version);
    const db::RigLog& clean = clean_log();
    ASSERT_EQ(got.rows(), clean.rows());
    for (const char* c : {"t", "u1", "u2", "p1", "p2", "x", "f"})
      for (std::size_t k = 0; k < clean.rows(); ++k)
        ASSERT_LE(std::abs(got.column(c)[k] - clean.column(c)[k]), 1e-12 * std::abs(clean.column(c)[k]) + 1e-300) << c << " " << k;
    EXPECT_EQ(got.meta("operator").value(), "test");
    EXPECT_EQ(got.meta("payload_kg").value(), "2");
  }
}

identify::IdentifyResult identify_one(const db::RigLog& log) {
  identify::IdentifyOptions options;
  std::string why;
  EXPECT_TRUE(options.IsValid(&why)) << why;
  return identify::identify({log}, {}, options);
}

bool inside(double v, const identify::ParameterEstimate& e) { return v >= e.ci_low && v <= e.ci_high; }

// Long (four identifications, about 20 s): labelled so that the sanitizer suite leaves it out.
// The ablation: the same rewrite with its commands time-averaged onto the grid instead of kept
// per row (docs/log-profiles.md, "Timing"), to show what that choice is worth.
TEST(IngestIdentify, TheRewrittenAndMatLogsIdentifyLikeTheCleanOne) {
  const identify::IdentifyResult clean = identify_one(clean_log());
  ASSERT_TRUE(clean.summary.ok) << clean.summary.FullReport();
  const identify::IdentifyResult from_csv = identify_one(import_rewritten_csv().segments.at(0).log);
  ASSERT_TRUE(from_csv.summary.ok) << from_csv.summary.FullReport();
  const identify::IdentifyResult averaged = identify_one(import_rewritten_csv(db::HeldResample::average).segments.at(0).log);
  ASSERT_TRUE(averaged.summary.ok) << averaged.summary.FullReport();
  const identify::IdentifyResult from_mat = identify_one(import_mat(MAT_FT_MAT73));
  ASSERT_TRUE(from_mat.summary.ok) << from_mat.summary.FullReport();
  int free = 0, averaged_inside = 0;
  for (std::size_t i = 0; i < clean.estimates.size(); ++i) {
    const auto& c = clean.estimates[i];
    if (c.fixed) continue;
    ++free;
    const auto& a = from_csv.estimates[i];
    const auto& b = averaged.estimates[i];
    const auto& m = from_mat.estimates[i];
    ASSERT_EQ(a.id, c.id);
    const bool b_inside = inside(b.estimate, c) && inside(c.estimate, b);
    averaged_inside += b_inside ? 1 : 0;
    std::cout << c.name << ": clean " << c.estimate << " [" << c.ci_low << ", " << c.ci_high << "]; csv " << a.estimate << " ["
              << a.ci_low << ", " << a.ci_high << "]; csv, commands averaged " << b.estimate << (b_inside ? "" : " (outside)")
              << "; mat " << m.estimate << "\n";
    EXPECT_TRUE(inside(a.estimate, c)) << c.name << ": the rewritten CSV outside the clean log's 95 % interval";
    EXPECT_TRUE(inside(c.estimate, a)) << c.name << ": the clean estimate outside the rewritten CSV's 95 % interval";
    EXPECT_TRUE(inside(m.estimate, c)) << c.name << ": the .mat file";
    EXPECT_NEAR(m.estimate, c.estimate, 1e-6 * std::abs(c.estimate)) << c.name;
    EXPECT_NEAR(b.estimate, c.estimate, 0.005 * std::abs(c.estimate)) << c.name;
  }
  std::cout << "commands averaged: " << averaged_inside << " of " << free << " inside the clean 95 % intervals\n";
  EXPECT_EQ(free, 13);
}

}  // namespace
}  // namespace pneuforce
