// The pilot station's static files (services/bridge/station), served by trustfly-bridge over
// HTTP on its WebSocket port. Resolution only: no sockets, the node answers the request.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace trustfly::bridge {

struct StationFile {
  std::filesystem::path path;  // canonical, inside the station folder
  std::string content_type;    // e.g. "text/html; charset=utf-8"
};

// The Content-Type of a file name by its extension ("index.html", "station.js", ...), or
// nullopt for an extension the station does not serve.
std::optional<std::string> stationContentType(std::string_view file_name);

// The file under `root` that the request target `target` (e.g. "/", "/station.js?v=2") names,
// or nullopt, which the caller answers with 404. "/" is "/index.html"; a query or fragment is
// ignored. Refused: a target not starting with '/', characters other than [A-Za-z0-9._-/]
// (so no percent-encoding, backslash or NUL), an empty segment or one starting with '.' (no
// "..", no hidden files), an extension stationContentType() does not know, anything that is not
// a regular file, and a file whose canonical path (symlinks resolved) leaves root's.
std::optional<StationFile> resolveStationFile(const std::filesystem::path& root,
                                              std::string_view target);

}  // namespace trustfly::bridge
