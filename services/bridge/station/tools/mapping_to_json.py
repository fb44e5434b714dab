#!/usr/bin/env python3
"""mapping.yaml -> mapping.json for the pilot station, checked: every key known and present,
every value of the right type and range; errors name the key (exit 2).
    mapping_to_json.py MAPPING.yaml OUT.json"""
import json
import sys

import yaml


class MappingError(Exception):
    pass


def number(node, key, lo, hi, where, integer=False):
    if key not in node:
        raise MappingError(f"{where}.{key}: missing")
    v = node[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (integer and not isinstance(v, int)):
        raise MappingError(f"{where}.{key}: {v!r} is not {'an integer' if integer else 'a number'}")
    if not lo <= v <= hi:
        raise MappingError(f"{where}.{key}: {v} is outside [{lo}, {hi}]")
    return v


def mapping(node, where, keys):
    if not isinstance(node, dict):
        raise MappingError(f"{where}: must be a mapping")
    for k in node:
        if k not in keys:
            raise MappingError(f"{where}.{k}: unknown key (known: {', '.join(sorted(keys))})")
    for k in keys:
        if k not in node:
            raise MappingError(f"{where}.{k}: missing")
    return node


def axis(node, where):
    mapping(node, where, {"axis", "full_scale"})
    return {"axis": number(node, "axis", 0, 15, where, True),
            "full_scale": number(node, "full_scale", -10.0, 10.0, where)}


def convert(doc):
    root = mapping(doc, "mapping", {"send_rate_hz", "gamepad", "keyboard"})
    g = mapping(root["gamepad"], "gamepad", {"deadman", "dead_zone", "step", "forward", "yaw_rate",
                                             "vertical"})
    d = mapping(g["deadman"], "gamepad.deadman", {"button", "min_value"})
    k = mapping(root["keyboard"], "keyboard", {"forward_mps", "yaw_rate_radps", "vertical_mps",
                                               "keys"})
    actions = {"forward", "backward", "left", "right", "up", "down"}
    keys = mapping(k["keys"], "keyboard.keys", actions)
    codes = {}
    for action in sorted(actions):
        v = keys[action]
        v = [v] if isinstance(v, str) else v
        if not isinstance(v, list) or not v or not all(isinstance(c, str) and c for c in v):
            raise MappingError(f"keyboard.keys.{action}: must be a key code or a list of them")
        codes[action] = v
    return {
        "send_rate_hz": number(root, "send_rate_hz", 10, 20, "mapping"),
        "gamepad": {
            "deadman": {"button": number(d, "button", 0, 31, "gamepad.deadman", True),
                        "min_value": number(d, "min_value", 0.01, 1.0, "gamepad.deadman")},
            "dead_zone": number(g, "dead_zone", 0.0, 0.9, "gamepad"),
            "step": number(g, "step", 0.001, 1.0, "gamepad"),
            "forward": axis(g["forward"], "gamepad.forward"),
            "yaw_rate": axis(g["yaw_rate"], "gamepad.yaw_rate"),
            "vertical": axis(g["vertical"], "gamepad.vertical"),
        },
        "keyboard": {
            "forward_mps": number(k, "forward_mps", 0.0, 10.0, "keyboard"),
            "yaw_rate_radps": number(k, "yaw_rate_radps", 0.0, 10.0, "keyboard"),
            "vertical_mps": number(k, "vertical_mps", 0.0, 10.0, "keyboard"),
            "keys": codes,
        },
    }


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        with open(sys.argv[1], encoding="utf-8") as f:
            out = convert(yaml.safe_load(f))
    except (OSError, yaml.YAMLError, MappingError) as e:
        print(f"{sys.argv[1]}: {e}", file=sys.stderr)
        return 2
    with open(sys.argv[2], "w", encoding="utf-8") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
