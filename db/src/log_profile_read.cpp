// Reading a log through a profile: units to SI, value checks, and the entry points.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "pneuforce/core/error.hpp"
#include "profiled_table.hpp"

namespace pneuforce::db {
namespace detail {

std::string ProfiledTable::where(std::size_t row) const {
  return row_line.empty() ? "element " + std::to_string(row + 1) : "line " + std::to_string(row_line[row]);
}

double to_si(const ChannelMap& map, double raw, double ambient_pa, double period_s) {
  double v = raw;
  switch (map.unit) {
    case Unit::V:
    case Unit::mV:
    case Unit::mV_per_V:
      v = map.gain * raw + map.offset;
      break;
    case Unit::kPa:
      v = raw * 1e3;
      break;
    case Unit::MPa:
      v = raw * 1e6;
      break;
    case Unit::bar:
      v = raw * 1e5;
      break;
    case Unit::psi:
      v = raw * 6894.757293168361;
      break;  // 0.45359237 kg * 9.80665 m/s^2 / (0.0254 m)^2
    case Unit::mm:
    case Unit::ms:
      v = raw * 1e-3;
      break;
    case Unit::um:
    case Unit::us:
      v = raw * 1e-6;
      break;
    case Unit::kN:
      v = raw * 1e3;
      break;
    case Unit::percent:
      v = raw * 1e-2;
      break;
    case Unit::sample:
      v = raw * period_s;
      break;
    default:
      break;
  }
  v *= map.sign;
  if (map.gauge) v += ambient_pa;
  return v;
}

std::string value_problem(Channel channel, double si) {
  if (value_ok(channel, si)) return "";
  char buf[160];
  switch (channel) {
    case Channel::p1:
    case Channel::p2:
    case Channel::ps:
      std::snprintf(buf, sizeof buf, "expected a finite absolute pressure above 0 Pa, found %.6g Pa after conversion",
                    si);
      return buf;
    case Channel::u1:
    case Channel::u2:
      std::snprintf(buf, sizeof buf, "expected a command in [-1.05, 1.05] after conversion, found %.6g", si);
      return buf;
    default:
      return "expected a finite value after conversion";
  }
}

std::string describe_raw(const ChannelMap& map, double raw) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.10g %s%s", raw, to_string(map.unit), map.gauge ? " gauge" : "");
  return buf;
}

bool strip_bom(std::string_view& text) {
  if (text.substr(0, 3) != "\xEF\xBB\xBF") return false;
  text.remove_prefix(3);
  return true;
}

std::string visible(std::string_view text, std::size_t max_bytes) {
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < max_bytes; ++i) {
    if (text.substr(i, 3) == "\xEF\xBB\xBF") {
      out += "<U+FEFF byte-order mark>";
      i += 2;
      continue;
    }
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      static const char kHex[] = "0123456789ABCDEF";
      out += "<0x";
      out += kHex[c >> 4];
      out += kHex[c & 0xf];
      out += '>';
    } else {
      out += text[i];
    }
  }
  if (text.size() > max_bytes) out += "...";
  return out;
}

}  // namespace detail

namespace {
// The file mapped into memory, read in place: a one-hour log is 300 MB, and copying it into a
// buffer costs more than parsing it.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw InputError(path + ": cannot open the log for reading");
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      size_ = static_cast<std::size_t>(st.st_size);
      void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
      if (p != MAP_FAILED) data_ = static_cast<const char*>(p);
    }
    if (!data_) {  // not a regular file, empty, or not mappable: read it
      size_ = 0;
      char buf[65536];
      ssize_t n = 0;
      while ((n = ::read(fd, buf, sizeof buf)) > 0) copy_.append(buf, static_cast<std::size_t>(n));
      if (n < 0) {
        ::close(fd);
        throw InputError(path + ": read failed");
      }
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view text() const { return data_ ? std::string_view(data_, size_) : std::string_view(copy_); }

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  std::string copy_;
};
}  // namespace

ProfiledLog profiled_log_from_string(std::string_view text, const std::string& source_name, const LogProfile& profile) {
  if (profile.format != LogFormat::csv)
    throw InputError(source_name + ": the profile " + profile.source +
                     " is for .mat files (format = \"mat\"), not text");
  return detail::segment_and_resample(detail::read_csv_table(text, source_name, profile), profile);
}

ProfiledLog read_profiled_log(const std::string& path, const LogProfile& profile) {
  if (profile.format == LogFormat::mat)
    return detail::segment_and_resample(detail::read_mat_table(path, profile), profile);
  const MappedFile file(path);
  return profiled_log_from_string(file.text(), path, profile);
}

std::vector<RigLog> read_rig_log(const std::string& path, const LogProfile& profile) {
  ProfiledLog read = read_profiled_log(path, profile);
  std::vector<RigLog> logs;
  for (auto& segment : read.segments) logs.push_back(std::move(segment.log));
  return logs;
}

}  // namespace pneuforce::db
