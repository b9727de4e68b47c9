#pragma once
// Rig logs for the tests: one good log and every malformed case of docs/rig-log.md, each with the
// position ("bad.csv:LINE:COL") and a phrase the error must contain.
#include <string>
#include <vector>

namespace pneuforce::db::testing_support {

inline std::string good_header() {
  return "# pneuforce rig log 1\n# rig: reference-sim\n# payload_kg: 3\n# supply_pa: 600000\n"
         "# sample_period_s: 0.001\n# operator: ada lovelace\n";
}

inline std::string good_log_text() {
  return good_header() +
         "t,u1,u2,p1,p2,x,f,f_ref,valve_temp\n"
         "0.000,0.0,0.0,334231.2,300000.0,0.045,50.0,50.0,301.5\n"
         "0.001,0.013,-0.013,334400.0,299870.0,0.045,50.1,50.0,301.5\n"
         "0.002,0.020,-0.020,334500.0,299800.0,0.045,50.2,50.0,301.5\n";
}

struct MalformedLog {
  const char* what;
  std::string text;
  std::string position;  // the error starts with this
  std::string expected;  // and contains this
};

inline std::vector<MalformedLog> malformed_logs() {
  const std::string h = good_header();  // 6 lines; the header row is line 7
  const std::string cols = "t,u1,u2,p1,p2,x,f\n";
  const std::string r0 = "0.000,0.0,0.0,334231.2,300000.0,0.045,50.0\n";
  return {
      {"missing required column", h + "t,u1,u2,p1,p2,x\n0,0,0,1,1,0\n", "bad.csv:7:1:", "missing required column 'f'"},
      {"not a number", h + cols + r0 + "0.001,0.0,abc,334231.2,300000.0,0.045,50.0\n",
       "bad.csv:9:11:", "column 'u2': expected a finite number"},
      {"empty field", h + cols + r0 + "0.001,0.0,0.0,,300000.0,0.045,50.0\n",
       "bad.csv:9:15:", "column 'p1': expected a finite number"},
      {"infinite", h + cols + r0 + "0.001,0.0,0.0,334231.2,300000.0,0.045,inf\n",
       "bad.csv:9:39:", "column 'f': expected a finite number"},
      {"nan", h + cols + r0 + "0.001,0.0,0.0,334231.2,300000.0,nan,50\n",
       "bad.csv:9:33:", "column 'x': expected a finite number"},
      {"time goes back", h + cols + r0 + "0.001,0,0,1e5,1e5,0,0\n0.0005,0,0,1e5,1e5,0,0\n",
       "bad.csv:10:1:", "expected time to increase"},
      {"time repeats", h + cols + r0 + "0.000,0,0,1e5,1e5,0,0\n", "bad.csv:9:1:", "expected time to increase"},
      {"time jumps", h + cols + r0 + "0.001,0,0,1e5,1e5,0,0\n0.003,0,0,1e5,1e5,0,0\n", "bad.csv:10:1:", "uniform step"},
      {"step off period", h + cols + r0 + "0.00102,0,0,1e5,1e5,0,0\n", "bad.csv:9:1:", "uniform step of 0.001 s"},
      {"jump without period",
       "# pneuforce rig log 1\n" + cols + "0,0,0,1,1,0,0\n0.01,0,0,1,1,0,0\n0.02,0,0,1,1,0,0\n0.05,0,0,1,1,0,0\n",
       "bad.csv:6:1:", "median step"},
      {"zero pressure", h + cols + r0 + "0.001,0.0,0.0,0,300000.0,0.045,50.0\n", "bad.csv:9:15:", "above 0 Pa"},
      {"negative pressure", h + cols + r0 + "0.001,0.0,0.0,1,-2,0.045,50.0\n", "bad.csv:9:17:", "column 'p2'"},
      {"supply pressure", h + "t,u1,u2,p1,p2,x,f,ps\n0,0,0,1,1,0,0,0\n", "bad.csv:8:15:", "column 'ps'"},
      {"command too large", h + cols + r0 + "0.001,1.06,0.0,1,1,0.045,50.0\n", "bad.csv:9:7:", "[-1.05, 1.05]"},
      {"command too small", h + cols + r0 + "0.001,0,-1.2,1,1,0.045,50.0\n", "bad.csv:9:9:", "column 'u2'"},
      {"truncated last line", h + cols + r0 + "0.001,0.0,0.0,33423", "bad.csv:9:20:", "truncated last line"},
      {"too few fields", h + cols + r0 + "0.001,0.0,0.0,1,1,0.045\n", "bad.csv:9:24:", "expected 7 fields"},
      {"too many fields", h + cols + r0 + "0.001,0.0,0.0,1,1,0.045,50,7\n", "bad.csv:9:28:", "expected 7 fields"},
      {"empty line", h + cols + r0 + "\n0.001,0.0,0.0,1,1,0.045,50\n", "bad.csv:9:1:", "empty line"},
      {"no format line", cols + r0, "bad.csv:1:1:", "pneuforce rig log 1"},
      {"wrong version", "# pneuforce rig log 2\n" + cols + r0, "bad.csv:1:21:", "format version 1"},
      {"bad metadata line", "# pneuforce rig log 1\n# no colon here\n" + cols + r0, "bad.csv:2:1:", "'# key: value'"},
      {"bad period", "# pneuforce rig log 1\n# sample_period_s: -1\n" + cols + r0, "bad.csv:2:19:", "sample_period_s"},
      // Found by fuzz_rig_log: a carriage return inside a value read back as nothing once written.
      {"control character in metadata", "# pneuforce rig log 1\n#r:\r\t\n" + cols + r0,
       "bad.csv:2:4:", "control character 0x0D"},
      {"control character in a column name", h + "t,u1,u2,p1,p2,x,f,a\001z\n" + r0,
       "bad.csv:7:20:", "control character 0x01"},
      {"duplicate column", h + "t,u1,u2,p1,p2,x,f,u1\n", "bad.csv:7:19:", "appears twice"},
      {"no rows", h + cols, "bad.csv:8:1:", "at least one data row"},
      {"empty file", "", "bad.csv:1:1:", "empty file"},
  };
}

}  // namespace pneuforce::db::testing_support
