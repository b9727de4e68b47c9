#pragma once
// Helpers for the database tests: a fresh directory per test, file bytes, and small child
// processes (fork) that write into a database while the test watches from outside.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace pneuforce::db::testing_support {

class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "pneuforce-db-XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// A child process running `body` (its return value is the exit status; an exception exits 3).
// The parent must not hold threads (no open Store with a running run) when it forks.
struct Child {
  pid_t pid = -1;
  int from_child = -1;  // read end of a pipe the child writes lines to
  int to_child = -1;    // write end of a pipe the child reads from

  static Child start(const std::function<int(int out_fd, int in_fd)>& body) {
    int up[2], down[2];
    if (pipe(up) != 0 || pipe(down) != 0) throw std::runtime_error("pipe failed");
    Child c;
    c.pid = fork();
    if (c.pid < 0) throw std::runtime_error("fork failed");
    if (c.pid == 0) {
      close(up[0]);
      close(down[1]);
      int status = 3;
      try {
        status = body(up[1], down[0]);
      } catch (const std::exception& e) {
        const std::string line = std::string("error ") + e.what() + "\n";
        [[maybe_unused]] auto n = write(up[1], line.data(), line.size());
      }
      _exit(status);
    }
    close(up[1]);
    close(down[0]);
    c.from_child = up[0];
    c.to_child = down[1];
    return c;
  }

  // The next line the child wrote ("" at end of file).
  std::string read_line() const {
    std::string line;
    char ch;
    while (read(from_child, &ch, 1) == 1) {
      if (ch == '\n') return line;
      line += ch;
    }
    return line;
  }

  void send(const std::string& text) const { [[maybe_unused]] auto n = write(to_child, text.data(), text.size()); }

  // Exit status, or 128 + signal when killed.
  int wait() {
    int status = 0;
    waitpid(pid, &status, 0);
    close(from_child);
    close(to_child);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
};

inline void write_line(int fd, const std::string& text) {
  const std::string line = text + "\n";
  [[maybe_unused]] auto n = write(fd, line.data(), line.size());
}

inline std::string read_char(int fd) {
  char ch = 0;
  return read(fd, &ch, 1) == 1 ? std::string(1, ch) : std::string();
}

}  // namespace pneuforce::db::testing_support
