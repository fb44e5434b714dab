"""The flight cache: a flight's results filed under a content hash of everything that decides them.

    CACHE/<key>/         metrics.json, timeline.csv, forest.csv (what the flight wrote),
                         mission.log (its output), flight.json (the key's inputs, host, wall time)

key = sha256 of the mission binary's bytes, the contents of the config files it reads under
--root (MISSION_CONFIG_FILES) and the flight's identity (forest, method, pilot, seed, pilot
style, trust coupling). The same key means the same flight: a batch mission is deterministic.

An entry is written into CACHE/.tmp-*/ and renamed into place when complete, so an interrupted
write leaves no entry (a stale .tmp-* folder is ignored and removed by the next run). Only
successful flights are cached; a failed one is flown again next time.
"""
import hashlib
import json
import os
import shutil
import tempfile
import time

# The YAML files trustfly-mission reads under --root: MissionConfigs loadMissionConfigs
# (services/mission/core/src/mission.cpp). Used when the binary cannot list them itself
# (trustfly-mission --check-config).
MISSION_CONFIG_FILES = [
    "simulator/config/simulator.yaml",
    "services/perception/config/perception.yaml",
    "services/trust/config/trust.yaml",
    "services/planner/config/planner.yaml",
    "services/operator/config/pilots.yaml",
    "services/mission/config/mission.yaml",
]
KEY_VERSION = 1  # bump when the key's inputs change meaning
TMP_PREFIX = ".tmp-"
STALE_TMP_S = 24 * 3600.0


def flight_key(binary_sha256, configs, identity):
    """Hex sha256 of the binary digest, {relative config path: sha256} and the flight's
    identity (a dict of its flags as strings)."""
    doc = {"version": KEY_VERSION, "binary_sha256": binary_sha256, "configs": configs,
           "flight": identity}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode("utf-8")).hexdigest()


class FlightCache:
    def __init__(self, root):
        self.root = os.path.abspath(root)
        os.makedirs(self.root, exist_ok=True)
        self._clean_stale_tmp()

    def _clean_stale_tmp(self):
        """Remove .tmp-* folders of interrupted writes (older than a day: a writer that is still
        running on this cache is left alone)."""
        now = time.time()
        for name in os.listdir(self.root):
            path = os.path.join(self.root, name)
            if name.startswith(TMP_PREFIX) and os.path.isdir(path):
                try:
                    if now - os.path.getmtime(path) > STALE_TMP_S:
                        shutil.rmtree(path, ignore_errors=True)
                except OSError:
                    pass

    def path(self, key):
        return os.path.join(self.root, key)

    def load(self, key):
        """The metrics of a complete entry, or None (absent or unreadable: flown again)."""
        try:
            with open(os.path.join(self.path(key), "metrics.json"), encoding="utf-8") as f:
                metrics = json.load(f)
        except (OSError, ValueError):
            return None
        return metrics if isinstance(metrics, dict) else None

    def store(self, key, files, log, info):
        """Write an entry atomically: files ({name: bytes}), mission.log and flight.json (info).
        Returns the entry's path. An entry that appeared meanwhile (another run of the same
        flight) is kept; both are the same flight."""
        final = self.path(key)
        tmp = tempfile.mkdtemp(prefix=TMP_PREFIX, dir=self.root)
        try:
            for name, data in files.items():
                with open(os.path.join(tmp, os.path.basename(name)), "wb") as f:
                    f.write(data)
            with open(os.path.join(tmp, "mission.log"), "w", encoding="utf-8") as f:
                f.write(log)
            with open(os.path.join(tmp, "flight.json"), "w", encoding="utf-8") as f:
                json.dump(dict(info, key=key), f, indent=1, sort_keys=True)
                f.write("\n")
            for name in os.listdir(tmp):  # the data reaches the disk before the entry exists
                with open(os.path.join(tmp, name), "rb") as f:
                    os.fsync(f.fileno())
            try:
                os.rename(tmp, final)
            except OSError:
                if self.load(key) is not None:  # a complete entry: keep it
                    shutil.rmtree(tmp, ignore_errors=True)
                else:  # an unreadable one: replace it
                    shutil.rmtree(final, ignore_errors=True)
                    os.rename(tmp, final)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return final

    def place(self, key, dest):
        """Copy an entry's files into a flight folder (each file replaced atomically)."""
        os.makedirs(dest, exist_ok=True)
        src = self.path(key)
        for name in os.listdir(src):
            path = os.path.join(src, name)
            if not os.path.isfile(path):
                continue
            tmp = os.path.join(dest, f".{name}.tmp{os.getpid()}")
            shutil.copyfile(path, tmp)
            os.replace(tmp, os.path.join(dest, name))
