#!/usr/bin/env python3
"""A mission's MCAP recording read by an independent reader.

Flies a short sparse lockstep mission with `orchestration/trustfly fly` (recording on by
default), then reads OUT/mission.mcap with Foxglove's npm packages (@mcap/core, rosmsg2
serialization; read_mission_mcap.cjs) and checks that
  - the file is a valid ros2-profile MCAP: summary, statistics, chunk indexes, CRCs, every channel
    with a ros2msg schema, cdr encoding and offered_qos_profiles, messages in log-time order;
  - every message of every channel decodes with the schema embedded in the file;
  - the counts agree with the statistics, with rosbag2's metadata.yaml beside it and with the
    recorder's own counter, and /clock has one sample per 10 ms state tick of the flight;
  - /clock values are the log times, and odometry positions equal the sim's timeline.csv at the
    same sim times.
    test_mission_recording.py BUILD_DIR NPM_DIR
Exit 0 pass, 1 fail, 77 skipped (no Node.js packages)."""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
sys.path.insert(0, os.path.join(ROOT, "tests", "tools"))
from script_checks import Failed, check  # noqa: E402

TOPICS = {"/clock", "/tf", "/trustfly/odom", "/trustfly/trust", "/trustfly/planned_path",
          "/trustfly/candidate_paths", "/trustfly/forest", "/trustfly/occupancy",
          "/trustfly/cloud", "/trustfly/esdf_slice"}
TIMEOUT_S = 12


def close(a, b):
    return abs(a - b) <= 1e-4 * max(1.0, abs(b))


def main():
    build, npm_dir = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    node = shutil.which("node")
    if node is None or not os.path.isdir(os.path.join(npm_dir, "node_modules", "@mcap", "core")):
        print("SKIPPED: Node.js or the npm packages (mcap.npm_install) are missing")
        return 77
    import yaml
    out = tempfile.mkdtemp(prefix="tf-recording-")
    try:
        env = dict(os.environ, TRUSTFLY_BUILD_DIR=build)
        env.pop("ROS_DOMAIN_ID", None)
        r = subprocess.run([sys.executable, os.path.join(ROOT, "orchestration", "trustfly"), "fly",
                            "--no-build", "--forest", "sparse", "--timeout-s", str(TIMEOUT_S),
                            "--out", out], env=env, capture_output=True, text=True, timeout=300)
        check(r.returncode == 0, f"fly exited {r.returncode}:\n{r.stdout[-3000:]}{r.stderr[-3000:]}")
        mcap_path = os.path.join(out, "mission.mcap")
        check(os.path.isfile(mcap_path), "no mission.mcap in the report folder")
        rd = subprocess.run([node, os.path.join(HERE, "read_mission_mcap.cjs"), npm_dir, mcap_path],
                            capture_output=True, text=True, timeout=120)
        check(rd.returncode == 0, f"the reader failed: {rd.stdout[-2000:]}{rd.stderr[-2000:]}")
        doc = json.loads(rd.stdout)
        check(doc["header"]["profile"] == "ros2", f"profile {doc['header']['profile']!r}")
        check({c["topic"] for c in doc["channels"]} == TOPICS,
              f"channels {sorted(c['topic'] for c in doc['channels'])}")
        for c in doc["channels"]:
            check(c["schemaEncoding"] == "ros2msg" and c["messageEncoding"] == "cdr" and c["hasQos"],
                  f"channel {c}")
        counts = doc["counts"]
        total = sum(counts.values())
        check(int(doc["statistics"]["messageCount"]) == total,
              f"statistics say {doc['statistics']['messageCount']} messages, the indexes {total}")
        check(doc["chunkIndexes"] == doc["statistics"]["chunkCount"] > 0, "chunk indexes")
        check(doc["ordered"], "messages out of log-time order")
        check(not any(doc["decodeErrors"].values()), f"decode errors {doc['decodeErrors']}")
        for topic in ("/clock", "/tf", "/trustfly/odom", "/trustfly/trust", "/trustfly/forest",
                      "/trustfly/planned_path"):
            check(counts[topic] > 0, f"no {topic} message")

        with open(os.path.join(out, "metadata.yaml")) as f:
            bag = yaml.safe_load(f)["rosbag2_bagfile_information"]
        check(bag["message_count"] == total, f"metadata.yaml: {bag['message_count']} != {total}")
        bag_counts = {t["topic_metadata"]["name"]: t["message_count"]
                      for t in bag["topics_with_message_count"]}
        check(bag_counts == counts, f"metadata.yaml counts {bag_counts} != {counts}")
        with open(os.path.join(out, "logs", "record.log")) as f:
            line = [l for l in f if l.startswith("trustfly-record: received=")][-1]
        counters = dict(kv.split("=") for kv in line.split()[1:])
        check(int(counters["written"]) == total and counters["dropped"] == "0",
              f"the recorder's counters {counters} differ from the file's {total} messages")
        lost = int(counters["lost"])

        with open(os.path.join(out, "metrics.json")) as f:
            duration = json.load(f)["duration_s"]
        ticks = round(duration / 0.01) + 1          # t = 0, 0.01, ..., duration
        clock = [(int(a), int(b)) for a, b in doc["clock"]]
        check(all(c == log for c, log in clock), "a /clock sample not logged at its own time")
        check(all(c % 10_000_000 == 0 for c, _ in clock) and
              all(b[0] > a[0] for a, b in zip(clock, clock[1:])), "/clock off the 10 ms ticks")
        gaps = sum((b[0] - a[0]) // 10_000_000 - 1 for a, b in zip(clock, clock[1:]))
        # Every tick is in the file, or among the samples the recorder counted as lost (a
        # publisher's keep-last history overtook a recorder that was not scheduled in time);
        # the sim's last tick may go out as it exits.
        check(clock[0][0] == 0 and gaps <= lost and ticks - 1 <= len(clock) + gaps <= ticks,
              f"{len(clock)} /clock samples, {gaps} missing inside, {lost} counted lost, "
              f"for {ticks} ticks")
        check(lost <= 0.02 * total, f"{lost} of {total} samples lost")

        with open(os.path.join(out, "timeline.csv")) as f:
            rows = {round(float(r["t_s"]) * 1e9): r for r in csv.DictReader(f)}
        matched = 0
        for stamp, x, y, z, child in doc["odom"]:
            check(child == "base_link", f"odometry child frame {child!r}")
            row = rows.get(round(int(stamp) / 1e6) * 1_000_000)
            if row is None:
                continue
            matched += 1
            for v, key in ((x, "x_m"), (y, "y_m"), (z, "z_m")):
                check(close(v, float(row[key])),
                      f"odometry at {int(stamp) / 1e9:.2f} s: {key} {v} vs timeline {row[key]}")
        check(matched >= 0.9 * len(rows) and matched >= 100,
              f"{matched} odometry samples at timeline times (of {len(rows)} rows)")
        check(all(0.0 <= v <= 1.0 for _, v in doc["trust"]), "trust outside [0, 1]")
        print(f"pass: {total} messages in {doc['statistics']['chunkCount']} chunks ({lost} lost), "
              f"{counts['/clock']} /clock, {matched} odometry samples equal to the timeline")
        return 0
    except Failed as e:
        print(f"FAIL: {e}")
        return 1
    finally:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
