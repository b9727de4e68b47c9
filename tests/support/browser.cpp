#include "browser.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

namespace pneuforce::testing {

namespace fs = std::filesystem;

std::string chromium_path() {
  const char* env = std::getenv("PNEUFORCE_CHROMIUM");
  return env && *env ? env : "/usr/bin/chromium";
}

// Next to the test binary, i.e. inside the build directory.
std::filesystem::path artefact_dir() {
  const fs::path dir = fs::read_symlink("/proc/self/exe").parent_path() / "reports-artefacts";
  fs::create_directories(dir);
  return dir;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// One headless Chromium on a fresh profile with the network features off; `extra` adds the
// screenshot flags.
BrowserRun open_in_chromium(const fs::path& page, const std::string& extra) {
  const fs::path dir = artefact_dir();
  const fs::path profile =
      fs::temp_directory_path() / ("pneuforce-chromium-" + std::to_string(::getpid()) + "-" +
                                   std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  fs::create_directories(profile);
  const fs::path dom = dir / (page.stem().string() + ".dom.html"), log = dir / (page.stem().string() + ".chromium.log");
  const std::string command =
      "timeout 120 '" + chromium_path() +
      "' --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking"
      " --disable-component-update --disable-sync --disable-extensions --user-data-dir='" +
      profile.string() + "' --enable-logging=stderr --v=0 --virtual-time-budget=5000 " + extra + " 'file://" +
      fs::absolute(page).string() + "' > '" + dom.string() + "' 2> '" + log.string() + "'";
  BrowserRun run;
  run.exit_code = std::system(command.c_str());
  run.dom = read_file(dom);
  run.log = read_file(log);
  std::error_code ignored;
  fs::remove_all(profile, ignored);
  return run;
}

PageStatus status_of(const std::string& dom) {
  PageStatus s;
  std::smatch m;
  if (!std::regex_search(dom, m, std::regex("<div id=\"pf-status\"([^>]*)>([^<]*)</div>"))) return s;
  const std::string attributes = m[1], text = m[2];
  s.text = text;
  auto attribute = [&](const char* name) {
    std::smatch a;
    return std::regex_search(attributes, a, std::regex(std::string(name) + "=\"([^\"]*)\"")) ? a[1].str()
                                                                                             : std::string();
  };
  s.status = attribute("data-status");
  if (!attribute("data-charts-expected").empty()) s.expected = std::stol(attribute("data-charts-expected"));
  if (!attribute("data-charts-drawn").empty()) s.drawn = std::stol(attribute("data-charts-drawn"));
  return s;
}

std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto pos = text.find(needle); pos != std::string::npos; pos = text.find(needle, pos + needle.size())) ++n;
  return n;
}

std::string console_lines(const std::string& log) {
  std::string out;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);)
    if (line.find("CONSOLE") != std::string::npos || line.find("Uncaught") != std::string::npos) out += line + "\n";
  return out;
}

}  // namespace pneuforce::testing
