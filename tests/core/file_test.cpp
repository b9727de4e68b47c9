#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "pneuforce/core/error.hpp"
#include "pneuforce/core/file.hpp"

namespace pneuforce {
namespace {

TEST(ReadFile, ReturnsEveryByte) {
  const auto path = (std::filesystem::temp_directory_path() / "pneuforce-core-read-file.bin").string();
  const std::string bytes("a\0b\r\nlast line without newline", 31);
  std::ofstream(path, std::ios::binary) << bytes;
  EXPECT_EQ(read_file(path), bytes);
  std::filesystem::remove(path);
}

TEST(ReadFile, MissingFileIsAnInputErrorNamingIt) {
  try {
    read_file("/nonexistent/pneuforce/file.toml");
    FAIL() << "a missing file was read";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/pneuforce/file.toml: cannot open", 0), 0u) << e.what();
  }
}

TEST(Located, NamesTheKnownParts) {
  EXPECT_EQ(located("f.toml", 3, 7, "bad"), "f.toml:3:7: bad");
  EXPECT_EQ(located("f.toml", 0, 0, "bad"), "f.toml: bad");
}

}  // namespace
}  // namespace pneuforce
