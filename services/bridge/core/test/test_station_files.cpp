// resolveStationFile: the pilot station's files are served, nothing outside its folder is, and
// every way out (dot segments, encoded characters, symlinks) ends in "not found".
#include "trustfly/bridge/station_files.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace trustfly::bridge {
namespace {

namespace fs = std::filesystem;

class StationFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::path(::testing::TempDir()) / ("station_files_" + std::to_string(getpid()));
    fs::remove_all(base_);
    root_ = base_ / "station";
    fs::create_directories(root_ / "assets");
    write(root_ / "index.html", "<html></html>");
    write(root_ / "station.js", "0;");
    write(root_ / "mapping.json", "{}");
    write(root_ / "assets" / "icon.png", "png");
    write(root_ / "notes.bin", "binary");
    write(root_ / ".hidden.json", "{}");
    write(base_ / "secret.json", "{\"secret\": true}");
    fs::create_symlink(base_ / "secret.json", root_ / "link.json");
  }
  void TearDown() override { fs::remove_all(base_); }
  static void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

  fs::path base_, root_;
};

TEST_F(StationFiles, ServesThePageTheBundleAndTheMappingWithTheirContentTypes) {
  const auto index = resolveStationFile(root_, "/");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->path.filename(), "index.html");
  EXPECT_EQ(index->content_type, "text/html; charset=utf-8");
  const auto bundle = resolveStationFile(root_, "/station.js?v=3#top");
  ASSERT_TRUE(bundle);
  EXPECT_EQ(bundle->content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(resolveStationFile(root_, "/mapping.json")->content_type, "application/json");
  EXPECT_EQ(resolveStationFile(root_, "/assets/icon.png")->content_type, "image/png");
  EXPECT_EQ(resolveStationFile(root_, "/index.html")->path, index->path);
}

TEST_F(StationFiles, EverythingElseIsNotFound) {
  for (const char* target :
       {"", "index.html", "/missing.js", "/notes.bin", "/assets", "/assets/", "//index.html",
        "/../secret.json", "/assets/../../secret.json", "/./index.html", "/.hidden.json",
        "/%2e%2e/secret.json", "/..%2fsecret.json", "/assets\\..\\index.html",
        "/link.json"}) {
    EXPECT_FALSE(resolveStationFile(root_, target)) << target;
  }
  EXPECT_FALSE(resolveStationFile(root_, std::string_view("/index.html\0", 12)));
  EXPECT_FALSE(resolveStationFile(base_ / "no-such-folder", "/"));
}

TEST(StationContentType, KnownExtensionsOnly) {
  EXPECT_EQ(stationContentType("a.json"), "application/json");
  EXPECT_EQ(stationContentType("a.css"), "text/css; charset=utf-8");
  EXPECT_FALSE(stationContentType("a"));
  EXPECT_FALSE(stationContentType("a.exe"));
  EXPECT_FALSE(stationContentType("a.js.bak"));
}

}  // namespace
}  // namespace trustfly::bridge
