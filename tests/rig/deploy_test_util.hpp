#pragma once
// A temporary directory per test, and a Comedi rig file that points at a device that is not there.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace pneuforce::rig::testing {

class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "pneuforce-rig-XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string path(const std::string& name) const { return (path_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }

 private:
  std::filesystem::path path_;
};

inline constexpr const char* kComediRigToml = R"(name = "bench-1"
backend = "comedi"
[comedi]
device = "/dev/comedi-pneuforce-test"
[comedi.f]
subdevice = 0
channel = 0
aref = "diff"
unit_per_volt = 100.0
[comedi.p1]
channel = 1
unit_per_volt = 1.0e5
[comedi.p2]
channel = 2
unit_per_volt = 1.0e5
[comedi.x]
channel = 3
unit_per_volt = 0.01
[comedi.u1]
subdevice = 1
channel = 0
volts_at_minus1 = 0.0
volts_at_plus1 = 10.0
[comedi.u2]
subdevice = 1
channel = 1
volts_at_minus1 = 0.0
volts_at_plus1 = 10.0
)";

}  // namespace pneuforce::rig::testing
