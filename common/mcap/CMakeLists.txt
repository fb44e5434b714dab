# trustfly::mcap: MCAP file writer (chunks compressed with zstd or lz4, message indexes,
# summary), reader (summary or scan, messages in log-time order) and rosbag2's metadata.yaml.
# No DDS; libzstd and liblz4 from Debian via pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
add_library(trustfly_mcap
  src/crc32.cpp
  src/writer.cpp
  src/reader.cpp
  src/bag_metadata.cpp
)
add_library(trustfly::mcap ALIAS trustfly_mcap)
target_include_directories(trustfly_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(trustfly_mcap PUBLIC Threads::Threads
                                    PRIVATE PkgConfig::ZSTD PkgConfig::LZ4 yaml-cpp trustfly::options)

# The tests parse the files back with a parser of their own, check CRCs with zlib's crc32 and
# decompress with libzstd / liblz4.
pkg_check_modules(ZLIB_PC REQUIRED IMPORTED_TARGET zlib)
trustfly_add_gtest(NAME test_mcap_writer
  SOURCES test/test_writer.cpp test/test_bag_metadata.cpp
  LIBS trustfly::mcap PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::ZLIB_PC yaml-cpp
  LABELS unit
  TIMEOUT 60)

# The reader against the Writer's files, cut and corrupted ones and hand-built ones (the test
# parser walks the files to find what to cut or corrupt).
trustfly_add_gtest(NAME test_mcap_reader
  SOURCES test/test_reader.cpp
  LIBS trustfly::mcap PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::ZLIB_PC
  LABELS unit
  TIMEOUT 120)
