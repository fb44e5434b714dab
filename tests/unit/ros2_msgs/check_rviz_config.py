#!/usr/bin/python3
"""orchestration/rviz/trustfly.rviz is valid RViz2 YAML that matches the topic registry: fixed
frame `map`, a TF display, and every display topic exists in topics.hpp with the message type the
display class reads and a durability its publisher's QoS intent serves (a volatile subscription
would never see the latched forest; a transient-local one on a volatile topic would not match).
Negative controls: a wrong topic name and a wrong durability are caught.

    check_rviz_config.py RVIZ_FILE TOPICS_HPP
"""
import copy
import re
import sys

import yaml

# RViz2 display class -> ROS 2 type (as the registry's PubSubType names it).
DISPLAY_TYPES = {
    "rviz_default_plugins/Odometry": "nav_msgs::msg::OdometryPubSubType",
    "rviz_default_plugins/Path": "nav_msgs::msg::PathPubSubType",
    "rviz_default_plugins/MarkerArray": "visualization_msgs::msg::MarkerArrayPubSubType",
    "rviz_default_plugins/PointCloud2": "sensor_msgs::msg::PointCloud2PubSubType",
}
REQUIRED_TOPICS = {"/trustfly/odom", "/trustfly/planned_path", "/trustfly/candidate_paths",
                   "/trustfly/forest", "/trustfly/occupancy", "/trustfly/cloud",
                   "/trustfly/esdf_slice"}


def registry(topics_hpp_text):
    """ros name -> (PubSubType, intent) from the TopicSpec declarations."""
    out = {}
    for m in re.finditer(r'TopicSpec<([\w:]+)>\s+k\w+\{\s*"([^"]+)",\s*"([^"]+)"',
                         topics_hpp_text):
        out[m.group(2)] = (m.group(1), m.group(3))
    return out


def check(cfg, reg):
    errors = []
    vm = cfg.get("Visualization Manager", {})
    if vm.get("Global Options", {}).get("Fixed Frame") != "map":
        errors.append("fixed frame is not 'map'")
    displays = vm.get("Displays", [])
    if not any(d.get("Class") == "rviz_default_plugins/TF" for d in displays):
        errors.append("no TF display")
    seen = set()
    for d in displays:
        cls = d.get("Class", "")
        if cls not in DISPLAY_TYPES:
            continue
        topic = d.get("Topic", {})
        name = topic.get("Value")
        seen.add(name)
        if name not in reg:
            errors.append(f"{d.get('Name')}: topic {name} is not in the registry")
            continue
        typ, intent = reg[name]
        if typ.split("::")[-1] != DISPLAY_TYPES[cls].split("::")[-1] or \
                typ.split("::")[0] != DISPLAY_TYPES[cls].split("::")[0]:
            errors.append(f"{d.get('Name')}: {cls} cannot show {name} of type {typ}")
        want = "Transient Local" if intent == "latched" else "Volatile"
        if topic.get("Durability Policy") != want:
            errors.append(f"{d.get('Name')}: durability {topic.get('Durability Policy')} on "
                          f"{name} ({intent}), want {want}")
        if topic.get("Reliability Policy") not in ("Reliable", "Best Effort"):
            errors.append(f"{d.get('Name')}: reliability {topic.get('Reliability Policy')}")
    for name in sorted(REQUIRED_TOPICS - seen):
        errors.append(f"no display for {name}")
    return errors


def main():
    with open(sys.argv[1]) as f:
        cfg = yaml.safe_load(f)
    with open(sys.argv[2]) as f:
        reg = registry(f.read())
    failed = 0
    if len(reg) < 10:
        print(f"FAIL only {len(reg)} topics parsed from the registry")
        failed += 1
    errors = check(cfg, reg)
    for e in errors:
        print(f"FAIL {e}")
    failed += len(errors)
    if not errors:
        print(f"ok   RViz2 config matches {len(REQUIRED_TOPICS)} registry topics")
    # Negative controls on mutated copies.
    bad_topic = copy.deepcopy(cfg)
    bad_durability = copy.deepcopy(cfg)
    for d in bad_topic["Visualization Manager"]["Displays"]:
        if d.get("Topic", {}).get("Value") == "/trustfly/occupancy":
            d["Topic"]["Value"] = "/trustfly/cloud_typo"
    for d in bad_durability["Visualization Manager"]["Displays"]:
        if d.get("Topic", {}).get("Value") == "/trustfly/forest":
            d["Topic"]["Durability Policy"] = "Volatile"
    for what, mutated, expect in [("a topic not in the registry", bad_topic, "not in the registry"),
                                  ("a volatile subscription to a latched topic", bad_durability,
                                   "durability Volatile on /trustfly/forest")]:
        if any(expect in e for e in check(mutated, reg)):
            print(f"ok   negative control caught {what}")
        else:
            print(f"FAIL negative control: {what} was not caught")
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
