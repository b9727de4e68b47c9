// MATLAB .mat files: v5 and v7.3 written by matio itself read through a profile, pneuforce's
// own export read back bit for bit, runs export --format mat round trips, and every refusal
// names the file and the variable.
#include <matio.h>

#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "db_test_util.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/log_profile.hpp"
#include "pneuforce/db/mat_file.hpp"
#include "pneuforce/db/run_io.hpp"
#include "pneuforce/db/store.hpp"

namespace pneuforce::db {
namespace {

using ::testing::HasSubstr;
using testing_support::TempDir;

// A small log with values that do not print short (so that a text detour would show).
RigLog sample_log(std::size_t rows) {
  RigLog log;
  log.metadata = {{"rig", "bench-3"}, {"payload_kg", "2"}, {"supply_pa", "600000"}, {"operator name", "J. Doe"}};
  for (const char* c : {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref", "valve temp"}) log.add_column(c);
  for (std::size_t k = 0; k < rows; ++k) {
    const double t = static_cast<double>(k) * 1e-3;
    const double values[] = {t,
                             0.3 * std::sin(7.1 * t),
                             -0.3 * std::sin(7.1 * t),
                             3.2e5 + 4e4 * std::sin(6.0 * t) + 1.0 / 3.0,
                             3e5 - 4e4 * std::cos(6.0 * t),
                             0.045 + 1e-5 * std::sin(t) / 7.0,
                             50.0 + 20.0 * std::sin(6.0 * t + 0.1),
                             50.0,
                             300.0 + t / 3.0};
    for (std::size_t c = 0; c < log.columns.size(); ++c) log.data[c].push_back(values[c]);
  }
  return log;
}

void write_variable(mat_t* mat, const char* name, std::size_t rows, std::size_t cols, const std::vector<double>& data) {
  std::size_t dims[2] = {rows, cols};
  matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(data.data()), 0);
  ASSERT_NE(v, nullptr);
  ASSERT_EQ(Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE), 0);
  Mat_VarFree(v);
}

// A lab's layout written by matio directly: time in ms, pressures in one n x 2 matrix in kPa,
// the commands in one matrix, position in mm, force in N.
void write_lab_mat(const RigLog& log, const std::string& path, mat_ft version) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, version);
  ASSERT_NE(mat, nullptr);
  const std::size_t n = log.rows();
  std::vector<double> t_ms(n), u(2 * n), p(2 * n), x_mm(n);
  for (std::size_t k = 0; k < n; ++k) {
    t_ms[k] = log.column("t")[k] * 1e3;
    u[k] = log.column("u1")[k], u[n + k] = log.column("u2")[k];
    p[k] = log.column("p1")[k] / 1e3, p[n + k] = log.column("p2")[k] / 1e3;
    x_mm[k] = log.column("x")[k] * 1e3;
  }
  write_variable(mat, "time_ms", n, 1, t_ms);
  write_variable(mat, "U", n, 2, u);
  write_variable(mat, "P_kPa", n, 2, p);
  write_variable(mat, "pos_mm", 1, n, x_mm);  // a row vector: MATLAB users write both
  write_variable(mat, "F", n, 1, log.column("f"));
  Mat_Close(mat);
}

const char* const kLabProfile =
    "[file]\nformat = \"mat\"\n[metadata]\nrig = \"bench-3\"\npayload_kg = 2\nsample_period_s = 0.001\n"
    "[channels.t]\nvariable = \"time_ms\"\nunit = \"ms\"\n"
    "[channels.u1]\nvariable = \"U\"\ncolumn = 1\n[channels.u2]\nvariable = \"U\"\ncolumn = 2\n"
    "[channels.p1]\nvariable = \"P_kPa\"\ncolumn = 1\nunit = \"kPa\"\n[channels.p2]\nvariable = \"P_kPa\"\ncolumn = "
    "2\nunit = \"kPa\"\n"
    "[channels.x]\nvariable = \"pos_mm\"\nunit = \"mm\"\n[channels.f]\nvariable = \"F\"\n";

void expect_relative(const std::vector<double>& a, const std::vector<double>& b, double rel, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t k = 0; k < a.size(); ++k)
    ASSERT_LE(std::abs(a[k] - b[k]), rel * std::max(std::abs(b[k]), 1e-300)) << what << " row " << k;
}

class MatVersions : public ::testing::TestWithParam<mat_ft> {};

TEST_P(MatVersions, ALabLayoutWrittenByMatioReadsThroughAProfile) {
  TempDir dir;
  const RigLog log = sample_log(500);
  const std::string path = dir.file("lab.mat");
  write_lab_mat(log, path, GetParam());
  const LogProfile profile = log_profile_from_string(kLabProfile, "lab-mat.toml");
  const ProfiledLog read = read_profiled_log(path, profile);
  ASSERT_EQ(read.segments.size(), 1u);
  const RigLog& got = read.segments[0].log;
  EXPECT_FALSE(read.segments[0].timing.resampled);
  for (const char* c : {"t", "u1", "u2", "p1", "p2", "x", "f"}) expect_relative(got.column(c), log.column(c), 1e-12, c);
  EXPECT_EQ(got.meta("rig").value(), "bench-3");
  EXPECT_FALSE(got.column_index("f_ref"));
}

TEST_P(MatVersions, TheExportReadsBackBitForBit) {
  TempDir dir;
  const RigLog log = sample_log(300);
  const std::string path = dir.file("run.mat");
  write_mat_log(log, path, GetParam() == MAT_FT_MAT73 ? MatVersion::v73 : MatVersion::v5);
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  ASSERT_NE(mat, nullptr);
  EXPECT_EQ(Mat_GetVersion(mat), GetParam());
  matvar_t* extra = Mat_VarRead(mat, "valve_temp");  // the extra column under a MATLAB name
  ASSERT_NE(extra, nullptr);
  EXPECT_EQ(static_cast<const double*>(extra->data)[7], log.column("valve temp")[7]);
  Mat_VarFree(extra);
  Mat_Close(mat);

  LogProfile native = LogProfile::native_mat();
  native.channels[static_cast<std::size_t>(Channel::f_ref)] = native.channel(Channel::f);
  native.channels[static_cast<std::size_t>(Channel::f_ref)].column = "f_ref";
  const RigLog got = read_profiled_log(path, native).segments.at(0).log;
  for (const char* c : {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref"}) EXPECT_EQ(got.column(c), log.column(c)) << c;
  EXPECT_EQ(got.meta("operator_name").value(), "J. Doe");
  EXPECT_EQ(got.meta("supply_pa").value(), "600000");
}

INSTANTIATE_TEST_SUITE_P(V5AndV73, MatVersions, ::testing::Values(MAT_FT_MAT5, MAT_FT_MAT73), [](const auto& info) {
  return info.param == MAT_FT_MAT73 ? std::string("v73") : std::string("v5");
});

TEST(MatExport, RunsExportFormatMatRoundTrips) {
  TempDir dir;
  auto store = Store::open(dir.file("runs.db"));
  RigLog log = sample_log(400);
  log.metadata.push_back({"sample_period_s", "0.001"});
  NewRun run;
  run.kind = RunKind::experiment;
  run.name = "source";
  const std::string id = store->import_rig_log(log, run);
  for (const auto format : {ExportFormat::mat, ExportFormat::mat73}) {
    const std::string path = dir.file(format == ExportFormat::mat ? "out5.mat" : "out73.mat");
    export_run(*store, id, path, format);
    const auto runs = import_log_file(*store, path, nullptr);  // a .mat without a profile: pneuforce's own layout
    ASSERT_EQ(runs.size(), 1u);
    const RigLog back = store->samples(runs[0].id);
    for (const char* c : {"t", "u1", "u2", "p1", "p2", "x", "f"})
      expect_relative(back.column(c), log.column(c), 1e-12, c);
    EXPECT_EQ(back.meta("run_id").value(), id);
    EXPECT_EQ(back.meta("payload_kg").value(), "2");
  }
}

std::string refusal(const std::string& path, const std::string& profile_text) {
  try {
    read_profiled_log(path, log_profile_from_string(profile_text, "lab-mat.toml"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(MatFile, RefusalsNameTheFileAndTheVariable) {
  TempDir dir;
  const std::string path = dir.file("lab.mat");
  write_lab_mat(sample_log(50), path, MAT_FT_MAT5);
  std::string profile = kLabProfile;
  std::string bad = profile;
  bad.replace(bad.find("\"F\""), 3, "\"Force\"");
  EXPECT_THAT(
      refusal(path, bad),
      HasSubstr(path +
                ": variable 'Force' (the profile's channels.f.variable, lab-mat.toml:28) is missing; the file has"));
  EXPECT_THAT(refusal(path, bad), HasSubstr("P_kPa"));
  bad = profile;
  bad.replace(bad.find("column = 2\nunit = \"kPa\""), 10, "column = 3");
  EXPECT_THAT(refusal(path, bad), HasSubstr("variable 'P_kPa' (the profile's channels.p2.variable, lab-mat.toml:21): "
                                            "column 3 asked, the matrix is 50x2"));
  bad = profile;
  const std::string u1 = "variable = \"U\"\ncolumn = 1";
  bad.replace(bad.find(u1), u1.size(), "variable = \"U\"");
  EXPECT_THAT(
      refusal(path, bad),
      HasSubstr(
          "variable 'U' (the profile's channels.u1.variable, lab-mat.toml:11): a 50x2 matrix; expected a vector"));
  EXPECT_THAT(
      refusal(path, profile + "[channels.ps]\nvariable = \"P_kPa\"\ncolumn = 1\nunit = \"kPa\"\nsign = -1\n"),
      HasSubstr(
          path +
          ": variable 'P_kPa' column 1 element 1 (channel 'ps'): expected a finite absolute pressure above 0 Pa"));
  EXPECT_THAT(refusal(path, std::string(kLabProfile)
                                .replace(std::string(kLabProfile).find("format = \"mat\"\n") + 15, 0,
                                         "metadata_struct = \"info\"\n")),
              HasSubstr(path + ": variable 'info' (the profile's [file] metadata_struct) is missing"));

  // Variables of different lengths, and one that is not numeric.
  mat_t* mat = Mat_CreateVer(dir.file("short.mat").c_str(), nullptr, MAT_FT_MAT5);
  const RigLog log = sample_log(50);
  write_variable(mat, "time_ms", 50, 1, log.column("t"));
  write_variable(mat, "U", 50, 2, std::vector<double>(100, 0.0));
  write_variable(mat, "P_kPa", 49, 2, std::vector<double>(98, 300.0));
  write_variable(mat, "pos_mm", 50, 1, log.column("x"));
  std::size_t dims[2] = {1, 3};
  matvar_t* text = Mat_VarCreate("F", MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>("abc"), 0);
  Mat_VarWrite(mat, text, MAT_COMPRESSION_NONE);
  Mat_VarFree(text);
  Mat_Close(mat);
  EXPECT_THAT(refusal(dir.file("short.mat"), profile),
              HasSubstr("variable 'P_kPa' column 1 has 49 samples but variable 'time_ms' has 50"));
  testing_support::write_file(dir.file("not.mat"), "t,u1\n0,0\n");
  EXPECT_THAT(refusal(dir.file("not.mat"), profile), HasSubstr(dir.file("not.mat") + ": not a MATLAB .mat file"));
}

TEST(MatFile, ANonNumericVariableIsRefused) {
  TempDir dir;
  mat_t* mat = Mat_CreateVer(dir.file("c.mat").c_str(), nullptr, MAT_FT_MAT73);
  const RigLog log = sample_log(20);
  for (const char* c : {"t", "u1", "u2", "p1", "p2", "x"}) write_variable(mat, c, 20, 1, log.column(c));
  std::size_t dims[2] = {1, 3};
  matvar_t* text = Mat_VarCreate("f", MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>("abc"), 0);
  Mat_VarWrite(mat, text, MAT_COMPRESSION_NONE);
  Mat_VarFree(text);
  Mat_Close(mat);
  try {
    read_profiled_log(dir.file("c.mat"), LogProfile::native_mat());
    FAIL() << "a char variable was read as a channel";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("c.mat: variable 'f' (the profile's channels.f.variable"));
    EXPECT_THAT(e.what(), HasSubstr("expected a real numeric array"));
  }
}

}  // namespace
}  // namespace pneuforce::db
