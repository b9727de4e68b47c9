#pragma once
// Headless Chromium for tests: opens a page from disk on a fresh profile with the network
// features off, and reads back the dumped DOM and the console log, so that a test can check a
// generated report rendered (the page's #pf-status element) and logged no script error.
#include <filesystem>
#include <string>

namespace pneuforce::testing {

std::string chromium_path();  // $PNEUFORCE_CHROMIUM or /usr/bin/chromium
// A folder next to the test binary (inside the build directory) for pages, DOM dumps, logs
// and screenshots kept as test artefacts.
std::filesystem::path artefact_dir();
std::string read_file(const std::filesystem::path& path);

struct BrowserRun {
  int exit_code = -1;
  std::string dom, log;
};
// `extra` adds flags (--dump-dom, --screenshot=...).
BrowserRun open_in_chromium(const std::filesystem::path& page, const std::string& extra);

struct PageStatus {
  std::string status, text;
  long expected = -1, drawn = -1;
};
PageStatus status_of(const std::string& dom);
std::size_t count(const std::string& text, const std::string& needle);
// The console and uncaught-error lines of a Chromium log.
std::string console_lines(const std::string& log);

}  // namespace pneuforce::testing
