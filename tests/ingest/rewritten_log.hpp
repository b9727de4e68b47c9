#pragma once
// The rewrite of a clean simulated log as other tools write it: a UTF-8 byte-order
// mark, CRLF, a LabVIEW header block, ';' with decimal commas, time in ms with +-50 us of
// uniform jitter on every timestamp, pressures in bar gauge, position in mm, commands in volts
// (5 V = closed), a load cell in volts with the opposite sign. The layout of
// docs/examples/labview-bench2.csv, so its profile reads it.
#include <matio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "pneuforce/db/rig_log.hpp"

namespace pneuforce::ingest_test {

inline std::string decimal_comma(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  std::string s = buf;
  for (char& c : s)
    if (c == '.') c = ',';
  return s;
}

// y of a log sampled every period_s, at time tau (Catmull-Rom cubic between the rows around it):
// what a sensor read at a jittered time would have shown, to third order in the period.
inline double cubic_at(const std::vector<double>& y, double period_s, double tau) {
  const double s = tau / period_s;
  const auto n = static_cast<long>(y.size());
  const double nearest = std::round(s);
  if (std::abs(s - nearest) < 1e-9) return y[static_cast<std::size_t>(nearest)];  // on a row
  const long k = std::clamp(static_cast<long>(std::floor(s)), 1L, n - 3);
  const double u = s - static_cast<double>(k);
  const double p0 = y[k - 1], p1 = y[k], p2 = y[k + 1], p3 = y[k + 2];
  return p1 + 0.5 * u * (p2 - p0 + u * (2 * p0 - 5 * p1 + 4 * p2 - p3 + u * (3 * (p1 - p2) + p3 - p0)));
}

// Row k is taken at t_k + e_k, e_k uniform in +-jitter_s, as a loop on a desktop PC samples: the
// sensors are read at that time (interpolated from the clean log, which sampled the same
// signals every period) and the row's command is the one the controller computed then.
inline std::string labview_rewrite(const db::RigLog& clean, double jitter_s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-jitter_s, jitter_s);
  std::string out = "\xEF\xBB\xBFLabVIEW Measurement\r\nOperator;bench 2\r\nDate;2026/12/14\r\n***End_of_Header***\r\n";
  out += "Time (ms);Valve A (V);Valve B (V);P chamber 1 (bar);P chamber 2 (bar);Position (mm);Load cell (V);Comment\r\n";
  const auto& t = clean.column("t");
  const double period = t[1] - t[0];
  for (std::size_t k = 0; k < clean.rows(); ++k) {
    // The first two and last three rows keep their times: the cubic needs rows on both sides.
    const double e = (k < 2 || k + 3 >= clean.rows()) ? 0.0 : jitter(rng);
    const double tau = t[k] + e - t[0];
    auto at = [&](const char* c) { return cubic_at(clean.column(c), period, tau); };
    out += decimal_comma("%.4f", (t[k] + e) * 1e3) + ";";
    out += decimal_comma("%.9f", 5.0 * clean.column("u1")[k] + 5.0) + ";";
    out += decimal_comma("%.9f", 5.0 * clean.column("u2")[k] + 5.0) + ";";
    out += decimal_comma("%.9f", (at("p1") - 101325.0) / 1e5) + ";";
    out += decimal_comma("%.9f", (at("p2") - 101325.0) / 1e5) + ";";
    out += decimal_comma("%.7f", at("x") * 1e3) + ";";
    out += decimal_comma("%.9f", -at("f") / 100.0) + ";ok\r\n";
  }
  return out;
}

// The layout of docs/examples/bench3.mat written by matio: k, u (n x 2), P_kPa (n x 2),
// pos_mm, F_kN, and a struct `info`.
inline bool write_bench3_mat(const db::RigLog& clean, const std::string& path, mat_ft version) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, version);
  if (!mat) return false;
  const std::size_t n = clean.rows();
  std::vector<double> k(n), u(2 * n), p(2 * n), x(n), f(n);
  for (std::size_t i = 0; i < n; ++i) {
    k[i] = static_cast<double>(i);
    u[i] = clean.column("u1")[i], u[n + i] = clean.column("u2")[i];
    p[i] = clean.column("p1")[i] / 1e3, p[n + i] = clean.column("p2")[i] / 1e3;
    x[i] = clean.column("x")[i] * 1e3;
    f[i] = clean.column("f")[i] / 1e3;
  }
  bool ok = true;
  auto put = [&](const char* name, std::size_t cols, std::vector<double>& data) {
    std::size_t dims[2] = {n, cols};
    matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data.data(), 0);
    ok = ok && v && Mat_VarWrite(mat, v, MAT_COMPRESSION_ZLIB) == 0;
    Mat_VarFree(v);
  };
  put("k", 1, k);
  put("u", 2, u);
  put("P_kPa", 2, p);
  put("pos_mm", 1, x);
  put("F_kN", 1, f);
  const char* fields[] = {"operator", nullptr};
  std::size_t one[2] = {1, 1};
  matvar_t* info = Mat_VarCreateStruct2("info", 2, one, fields);
  const char* who = "test";
  std::size_t dims[2] = {1, 4};
  Mat_VarSetStructFieldByName(info, "operator", 0, Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(who), 0));
  ok = ok && Mat_VarWrite(mat, info, MAT_COMPRESSION_NONE) == 0;
  Mat_VarFree(info);
  Mat_Close(mat);
  return ok;
}

}  // namespace pneuforce::ingest_test
