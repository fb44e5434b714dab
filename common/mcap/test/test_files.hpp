// Scratch files of the mcap tests: one folder per test process, removed when it ends.
#pragma once

#include "trustfly/mcap/writer.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <ostream>
#include <string>
#include <system_error>

namespace trustfly::mcap {

inline std::filesystem::path testRoot() {
  return std::filesystem::temp_directory_path() /
         ("trustfly_mcap_test_" + std::to_string(::getpid()));
}

// A path under the process's scratch folder (its parent folders created).
inline std::string testPath(const std::string& relative) {
  const std::filesystem::path p = testRoot() / relative;
  std::filesystem::create_directories(p.parent_path());
  return p.string();
}

class TestFilesCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(testRoot(), ignored);
  }
};
inline ::testing::Environment* const kTestFilesCleanup =
    ::testing::AddGlobalTestEnvironment(new TestFilesCleanup);

// Readable parameter names in test output ("zstd", not a byte dump).
inline void PrintTo(Compression c, std::ostream* os) {
  const std::string name = compressionName(c);
  *os << (name.empty() ? "none" : name);
}

}  // namespace trustfly::mcap
