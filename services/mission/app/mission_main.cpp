// trustfly-mission: one batch flight (all cores in this process, deterministic).
//   trustfly-mission [--forest sparse|medium|dense] [--method trust-aware|trust-unaware]
//                    [--pilot N] [--seed S] [--pilot-style gap|assistive]
//                    [--pilot-trust-coupling X] [--script FILE] [--trust-pin T] [--goal-x M]
//                    [--planner-config FILE] [--out DIR] [--root REPO] [--no-timeline] [--quiet]
// Writes DIR/metrics.json, DIR/timeline.csv, DIR/forest.csv and prints a one-screen summary.
//   trustfly-mission --check-config [--root REPO] [--set KEY=VALUE ...] [--write-config DIR]
//                    [flight flags]
// Flies nothing: loads the effective configuration (the root's six config files, each --set
// applied) through the loaders a flight uses, prints the files it read (relative to the root,
// one per line) and exits 0, or prints one line naming the bad key or flag and exits 2.
#include "trustfly/common/config.hpp"
#include "trustfly/mission/mission.hpp"

#include "trustfly/simulator/forest_generator.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

void usage() {
  std::fprintf(stderr,
               "usage: trustfly-mission [--forest sparse|medium|dense] "
               "[--method trust-aware|trust-unaware] [--pilot N] [--seed S] [--out DIR] "
               "[--root REPO] [--no-timeline] [--quiet]\n"
               "  --pilot-style gap|assistive   synthetic pilot archetype (default gap)\n"
               "  --pilot-trust-coupling X      how strongly its tolerances follow its own trust\n"
               "                                (default 1; 0 = trust-blind)\n"
               "  --script FILE                 scripted commands (CSV t_s,forward_mps,\n"
               "                                yaw_rate_radps,vertical_mps) instead of a pilot\n"
               "  --trust-pin T                 the planner's trust input held at T\n"
               "  --goal-x M                    goal line at x = M (default: the forest's end)\n"
               "  --planner-config FILE         planner.yaml to use instead of the root's\n"
               "  --check-config                fly nothing: load and validate the effective\n"
               "                                configuration and the flight flags, print the\n"
               "                                config files read (exit 0) or the bad key\n"
               "                                (exit 2) (default: fly)\n"
               "  --set KEY=VALUE               with --check-config: override a config key, named\n"
               "                                from its file's top-level key (planner.selection.\n"
               "                                trust_weight=5, pilots[0].cruise_speed_mps=1.5);\n"
               "                                repeatable (default: none)\n"
               "  --write-config DIR            with --check-config: write the effective config\n"
               "                                files under DIR, a --root for flights (default:\n"
               "                                none written)\n");
}

bool makeDirs(const std::string& path) {
  std::string partial;
  for (size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || path[i] == '/') {
      if (!partial.empty()) mkdir(partial.c_str(), 0755);
    }
    if (i < path.size()) partial += path[i];
  }
  struct stat st {};
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// The files loadMissionConfigs reads under the root (services/mission/core/src/mission.cpp).
// --check-config loads an effective root holding only these, so a file missing from this list
// fails the check instead of going unnoticed.
const char* const kMissionConfigFiles[] = {
    "simulator/config/simulator.yaml",
    "services/perception/config/perception.yaml",
    "services/trust/config/trust.yaml",
    "services/planner/config/planner.yaml",
    "services/operator/config/pilots.yaml",
    "services/mission/config/mission.yaml",
};

struct KeyPart {
  std::string name;
  long index{-1};  // name[index] of a list; -1: no index
};

// "planner.selection.trust_weight" -> parts; "pilots[0].cruise_speed_mps" indexes a list.
std::vector<KeyPart> splitKey(const std::string& key) {
  std::vector<KeyPart> parts;
  std::stringstream ss(key);
  for (std::string text; std::getline(ss, text, '.');) {
    KeyPart part;
    const size_t open = text.find('[');
    part.name = text.substr(0, open);
    if (open != std::string::npos) {
      const std::string digits = text.substr(open + 1, text.size() - open - 2);
      if (text.back() != ']' || digits.empty() ||
          digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 6) {
        throw trustfly::ConfigError(key + ": '" + text + "' is not NAME or NAME[INDEX]");
      }
      part.index = std::stol(digits);
    }
    if (part.name.empty()) {
      throw trustfly::ConfigError(key + ": empty key component");
    }
    parts.push_back(part);
  }
  if (parts.empty() || key.back() == '.') {
    throw trustfly::ConfigError((key.empty() ? std::string("--set") : key) +
                                ": empty key component");
  }
  return parts;
}

// The value of KEY=VALUE: a YAML scalar kept as text (the loader converts and range-checks it
// as it does a file's), or a flow list or map when it starts with '[' or '{'.
YAML::Node overrideValue(const std::string& key, const std::string& text) {
  if (!text.empty() && (text[0] == '[' || text[0] == '{')) {
    try {
      return YAML::Load(text);
    } catch (const YAML::Exception& e) {
      throw trustfly::ConfigError(key + ": value '" + text +
                                  "' is not a YAML list or map: " + e.msg);
    }
  }
  return YAML::Node(text);
}

struct ConfigDoc {
  std::string file;  // relative to the root
  YAML::Node root;
  std::vector<std::string> applied;  // the KEY=VALUE set in it
};

// Sets KEY=VALUE in the document whose top-level key is KEY's first component. Sections that
// do not exist are created (the loader then names an unknown one).
void applyOverride(std::vector<ConfigDoc>& docs, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw trustfly::ConfigError("--set '" + assignment + "': expected KEY=VALUE");
  }
  const std::string key = assignment.substr(0, eq);
  const std::vector<KeyPart> parts = splitKey(key);
  const YAML::Node value = overrideValue(key, assignment.substr(eq + 1));
  ConfigDoc* doc = nullptr;
  std::string top_keys;
  for (ConfigDoc& d : docs) {
    if (!d.root.IsMap()) continue;
    for (const auto& kv : d.root) {
      const std::string name = kv.first.Scalar();
      top_keys += (top_keys.empty() ? "" : ", ") + name;
      if (name == parts[0].name) doc = &d;
    }
  }
  if (doc == nullptr) {
    throw trustfly::ConfigError(key + ": unknown config key (the top-level keys are " + top_keys +
                                ")");
  }
  doc->applied.push_back(assignment);
  YAML::Node node = doc->root;
  std::string path;
  for (size_t i = 0; i < parts.size(); ++i) {
    const KeyPart& part = parts[i];
    const bool last = i + 1 == parts.size();
    path += (path.empty() ? "" : ".") + part.name;
    if (part.index < 0) {
      if (last) {
        node[part.name] = value;
        return;
      }
      const YAML::Node existing = node[part.name];
      if (existing && existing.IsSequence()) {
        throw trustfly::ConfigError(key + ": " + path + " is a list; name an entry as " + path +
                                    "[INDEX]");
      }
      if (existing && !existing.IsNull() && !existing.IsMap()) {
        throw trustfly::ConfigError(key + ": " + path + " is a value, not a section");
      }
      if (!existing || !existing.IsMap()) node[part.name] = YAML::Node(YAML::NodeType::Map);
    } else {
      const YAML::Node list = node[part.name];
      if (!list || !list.IsSequence()) {
        throw trustfly::ConfigError(key + ": " + path + " is not a list");
      }
      if (part.index >= static_cast<long>(list.size())) {
        throw trustfly::ConfigError(key + ": index " + std::to_string(part.index) +
                                    " is out of range (" + path + " has " +
                                    std::to_string(list.size()) + " entries)");
      }
      path += "[" + std::to_string(part.index) + "]";
      if (last) {
        node[part.name][static_cast<std::size_t>(part.index)] = value;
        return;
      }
      YAML::Node entry = node[part.name][static_cast<std::size_t>(part.index)];
      node.reset(entry);  // rebind (operator= would copy content)
      continue;
    }
    YAML::Node child = node[part.name];
    node.reset(child);  // rebind (operator= would copy content)
  }
}

// Writes the effective configuration under `dir`: each file of the root, with the overrides
// applied to those they name (the others copied byte for byte).
void writeEffectiveConfig(const std::string& root, const std::vector<std::string>& overrides,
                          const std::string& dir) {
  namespace fs = std::filesystem;
  std::vector<ConfigDoc> docs;
  for (const char* file : kMissionConfigFiles) {
    docs.push_back({file, trustfly::loadYamlFile(root + "/" + file), {}});
  }
  for (const std::string& assignment : overrides) applyOverride(docs, assignment);
  for (ConfigDoc& d : docs) {
    const fs::path target = fs::path(dir) / d.file;
    std::error_code ec;
    fs::create_directories(target.parent_path(), ec);
    if (ec) {
      throw std::runtime_error("cannot create " + target.parent_path().string() + ": " +
                               ec.message());
    }
    if (d.applied.empty()) {
      fs::copy_file(root + "/" + d.file, target, fs::copy_options::overwrite_existing, ec);
      if (ec) throw std::runtime_error("cannot write " + target.string() + ": " + ec.message());
      continue;
    }
    // The header names the file's overrides sorted, so the same overrides give the same bytes
    // (the flight cache keys on them) in whatever order they were given.
    std::sort(d.applied.begin(), d.applied.end());
    std::string applied;
    for (const std::string& assignment : d.applied) applied += " --set " + assignment;
    YAML::Emitter emitter;
    emitter << d.root;
    std::ofstream out(target, std::ios::trunc);
    out << "# " << d.file << " with" << applied << " (trustfly-mission --check-config)\n"
        << emitter.c_str() << "\n";
    if (!out) throw std::runtime_error("cannot write " + target.string());
  }
}

// One line: newlines of a YAML parser message joined, the temporary root named as the root.
std::string oneLine(std::string text, const std::string& temp_root, const std::string& root) {
  for (size_t at; !temp_root.empty() && (at = text.find(temp_root)) != std::string::npos;) {
    text.replace(at, temp_root.size(), root);
  }
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return text;
}

// --check-config: loads the effective configuration as a flight would and validates the
// flight's flags against it. Returns the exit code (0 valid, 2 invalid, 1 I/O failure).
int checkConfig(const trustfly::mission::MissionSetup& setup, const std::string& root,
                const std::vector<std::string>& overrides, const std::string& write_dir,
                const std::string& planner_config) {
  namespace fs = std::filesystem;
  std::string temp_root;
  auto cleanup = [&temp_root]() {
    std::error_code ec;
    if (!temp_root.empty()) fs::remove_all(temp_root, ec);
  };
  int rc = 0;
  try {
    try {
      trustfly::mission::parseMethod(setup.id.method);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--method: ") + e.what());
    }
    try {
      trustfly::simulator::parseDensity(setup.id.forest);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--forest: ") + e.what());
    }
    // With overrides (or --write-config) the effective root is written to a temporary folder
    // first; --write-config gets a copy only once it has loaded.
    std::string effective_root = root;
    if (!overrides.empty() || !write_dir.empty()) {
      std::string pattern = (fs::temp_directory_path() / "trustfly-check-config-XXXXXX").string();
      if (mkdtemp(pattern.data()) == nullptr) {
        throw std::runtime_error("cannot create a temporary folder in " +
                                 fs::temp_directory_path().string());
      }
      temp_root = effective_root = pattern;
      writeEffectiveConfig(root, overrides, effective_root);
    }
    const trustfly::mission::MissionConfigs configs =
        trustfly::mission::loadMissionConfigs(effective_root);
    if (!planner_config.empty()) trustfly::planner::loadPlannerConfig(planner_config);
    if (setup.id.pilot < 1 || setup.id.pilot > static_cast<int>(configs.pilots.size())) {
      throw std::invalid_argument("--pilot " + std::to_string(setup.id.pilot) + " is not in 1.." +
                                  std::to_string(configs.pilots.size()));
    }
    if (!write_dir.empty()) {
      for (const char* file : kMissionConfigFiles) {
        const fs::path target = fs::path(write_dir) / file;
        std::error_code ec;
        fs::create_directories(target.parent_path(), ec);
        if (!ec) {
          fs::copy_file(fs::path(temp_root) / file, target, fs::copy_options::overwrite_existing,
                        ec);
        }
        if (ec) throw std::runtime_error("cannot write " + target.string() + ": " + ec.message());
      }
    }
    for (const char* file : kMissionConfigFiles) std::printf("%s\n", file);
  } catch (const trustfly::ConfigError& e) {
    std::fprintf(stderr, "trustfly-mission: config error: %s\n",
                 oneLine(e.what(), temp_root, root).c_str());
    rc = 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "trustfly-mission: %s\n", oneLine(e.what(), temp_root, root).c_str());
    rc = 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-mission: %s\n", oneLine(e.what(), temp_root, root).c_str());
    rc = 1;
  }
  cleanup();
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  trustfly::mission::MissionSetup setup;
  std::string out, root = TRUSTFLY_SOURCE_ROOT, script, planner_config, write_config;
  std::vector<std::string> overrides;
  bool quiet = false, check_config = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "trustfly-mission: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--forest") setup.id.forest = value();
      else if (a == "--method") setup.id.method = value();
      else if (a == "--pilot") setup.id.pilot = std::stoi(value());
      else if (a == "--seed") setup.id.seed = std::stoull(value());
      else if (a == "--pilot-style") setup.id.pilot_style = value();
      else if (a == "--pilot-trust-coupling") setup.id.pilot_trust_coupling = std::stod(value());
      else if (a == "--script") script = value();
      else if (a == "--trust-pin") setup.trust_pin = std::stod(value());
      else if (a == "--goal-x") setup.goal_x_m = std::stod(value());
      else if (a == "--planner-config") planner_config = value();
      else if (a == "--out") out = value();
      else if (a == "--root") root = value();
      else if (a == "--no-timeline") setup.keep_timeline = false;
      else if (a == "--quiet") quiet = true;
      else if (a == "--check-config") check_config = true;
      else if (a == "--set") overrides.push_back(value());
      else if (a == "--write-config") write_config = value();
      else if (a == "--help" || a == "-h") { usage(); return 0; }
      else { std::fprintf(stderr, "trustfly-mission: unknown argument '%s'\n", a.c_str()); usage(); return 2; }
    } catch (const std::exception&) {
      std::fprintf(stderr, "trustfly-mission: bad value for %s\n", a.c_str());
      return 2;
    }
  }
  auto badFlag = [](const char* flag, const std::string& why) {
    std::fprintf(stderr, "trustfly-mission: %s %s\n", flag, why.c_str());
    return 2;
  };
  if (!(setup.id.pilot_trust_coupling >= 0.0 && setup.id.pilot_trust_coupling <= 10.0)) {
    return badFlag("--pilot-trust-coupling", "must be in [0, 10]");
  }
  if (!std::isnan(setup.trust_pin) && !(setup.trust_pin >= 0.0 && setup.trust_pin <= 10.0)) {
    return badFlag("--trust-pin", "must be in [0, 10]");
  }
  if (!(setup.goal_x_m >= 0.0 && setup.goal_x_m <= 1e4)) {
    return badFlag("--goal-x", "must be in (0, 10000] m");
  }
  try {
    trustfly::op::parsePilotStyle(setup.id.pilot_style);
  } catch (const std::exception& e) {
    return badFlag("--pilot-style", e.what());
  }
  if (!check_config && (!overrides.empty() || !write_config.empty())) {
    return badFlag(overrides.empty() ? "--write-config" : "--set", "needs --check-config");
  }
  if (check_config) {
    if (!script.empty()) {
      try {
        trustfly::mission::loadCommandScript(script);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "trustfly-mission: %s\n", e.what());
        return 2;
      }
    }
    return checkConfig(setup, root, overrides, write_config, planner_config);
  }
  try {
    trustfly::mission::parseMethod(setup.id.method);
    if (!script.empty()) setup.script = trustfly::mission::loadCommandScript(script);
    trustfly::mission::MissionConfigs configs = trustfly::mission::loadMissionConfigs(root);
    if (!planner_config.empty()) {
      configs.planner = trustfly::planner::loadPlannerConfig(planner_config);
    }
    const auto t0 = std::chrono::steady_clock::now();
    const trustfly::mission::MissionResult r = trustfly::mission::runBatchMission(setup, configs);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!out.empty()) {
      if (!makeDirs(out)) {
        std::fprintf(stderr, "trustfly-mission: cannot create %s\n", out.c_str());
        return 1;
      }
      trustfly::mission::writeMetricsJson(out + "/metrics.json", r.metrics);
      trustfly::mission::writeForestCsv(out + "/forest.csv", r.world);
      if (setup.keep_timeline) trustfly::mission::writeTimelineCsv(out + "/timeline.csv", r.timeline);
    }
    const auto& m = r.metrics;
    if (!quiet) {
      std::fputs(trustfly::mission::formatSummary(m, wall_s).c_str(), stdout);
    }
    return 0;
  } catch (const trustfly::ConfigError& e) {
    std::fprintf(stderr, "trustfly-mission: config error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "trustfly-mission: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trustfly-mission: %s\n", e.what());
    return 1;
  }
}
