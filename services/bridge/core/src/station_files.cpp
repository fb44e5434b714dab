#include "trustfly/bridge/station_files.hpp"

#include <algorithm>
#include <array>
#include <system_error>
#include <utility>

namespace trustfly::bridge {

namespace fs = std::filesystem;

std::optional<std::string> stationContentType(std::string_view file_name) {
  static const std::array<std::pair<std::string_view, std::string_view>, 9> kTypes{{
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".json", "application/json"},
      {".css", "text/css; charset=utf-8"},
      {".map", "application/json"},
      {".png", "image/png"},
      {".svg", "image/svg+xml"},
      {".ico", "image/x-icon"},
      {".txt", "text/plain; charset=utf-8"},
  }};
  const auto dot = file_name.rfind('.');
  if (dot == std::string_view::npos) return std::nullopt;
  const std::string_view extension = file_name.substr(dot);
  for (const auto& [ext, type] : kTypes) {
    if (ext == extension) return std::string(type);
  }
  return std::nullopt;
}

std::optional<StationFile> resolveStationFile(const fs::path& root, std::string_view target) {
  std::string_view path = target.substr(0, target.find_first_of("?#"));
  if (path.empty() || path.front() != '/') return std::nullopt;
  std::string relative = path == "/" ? std::string("index.html") : std::string(path.substr(1));
  // Segment by segment: none empty, none starting with '.', only a conservative character set.
  std::size_t start = 0;
  while (start <= relative.size()) {
    const std::size_t end = std::min(relative.find('/', start), relative.size());
    const std::string_view segment(relative.data() + start, end - start);
    if (segment.empty() || segment.front() == '.') return std::nullopt;
    for (const char c : segment) {
      const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '_' || c == '-';
      if (!ok) return std::nullopt;
    }
    start = end + 1;
  }
  auto type = stationContentType(relative);
  if (!type) return std::nullopt;
  std::error_code ec;
  const fs::path canonical_root = fs::canonical(root, ec);
  if (ec) return std::nullopt;
  const fs::path file = fs::canonical(canonical_root / relative, ec);
  if (ec || !fs::is_regular_file(file, ec) || ec) return std::nullopt;
  // Inside root after symlinks are resolved: root's components are a prefix of the file's.
  auto r = canonical_root.begin();
  auto f = file.begin();
  for (; r != canonical_root.end(); ++r, ++f) {
    if (f == file.end() || *r != *f) return std::nullopt;
  }
  return StationFile{file, std::move(*type)};
}

}  // namespace trustfly::bridge
