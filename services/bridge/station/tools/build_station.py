#!/usr/bin/env python3
"""Builds the pilot station into the build tree (never the source tree): npm ci from the
committed package-lock.json into BIN/node_modules, esbuild bundles src/main.js into
BIN/dist/station.js, with index.html and mapping.json (mapping.yaml, checked) beside it.
BIN/dist is what trustfly-bridge serves by default (--station-dir).
    build_station.py --npm NPM --node NODE SRC BIN
npm ci runs again only when package-lock.json changed. When it fails (no registry), a message
and exit 0 without a new bundle, so the rest of the build goes on and the station's test skips
itself; a bad mapping.yaml or a bundling error is a build error (exit 1 or 2)."""
import argparse
import hashlib
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.dont_write_bytecode = True  # nothing written into the source tree
import mapping_to_json  # noqa: E402


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def copy_if_changed(src, dst):
    if not os.path.exists(dst) or sha256(src) != sha256(dst):
        shutil.copyfile(src, dst)


def npm_ci(npm, src, bin_dir):
    """True when BIN/node_modules holds exactly what the lockfile names."""
    for name in ("package.json", "package-lock.json"):
        copy_if_changed(os.path.join(src, name), os.path.join(bin_dir, name))
    stamp = os.path.join(bin_dir, "node_modules", ".trustfly-lock-sha256")
    want = sha256(os.path.join(src, "package-lock.json"))
    if os.path.exists(stamp) and open(stamp).read().strip() == want:
        return True
    try:
        r = subprocess.run([npm, "ci", "--no-audit", "--no-fund", "--loglevel=error"], cwd=bin_dir,
                           timeout=600)
        ok = r.returncode == 0
    except (OSError, subprocess.TimeoutExpired) as e:
        print(f"pilot station: npm ci: {e}", file=sys.stderr)
        ok = False
    if not ok:
        return False
    with open(stamp, "w") as f:
        f.write(want + "\n")
    return True


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--npm", required=True)
    p.add_argument("--node", required=True)
    p.add_argument("src")
    p.add_argument("bin")
    a = p.parse_args()
    src, bin_dir = os.path.abspath(a.src), os.path.abspath(a.bin)
    os.makedirs(bin_dir, exist_ok=True)
    if not npm_ci(a.npm, src, bin_dir):
        print("pilot station: npm ci failed (no npm registry?): the station is not bundled; "
              "trustfly-bridge serves no page and the station's test skips", file=sys.stderr)
        return 0
    tmp = os.path.join(bin_dir, "dist.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    try:
        with open(os.path.join(src, "mapping.yaml"), encoding="utf-8") as f:
            mapping = mapping_to_json.convert(mapping_to_json.yaml.safe_load(f))
    except (mapping_to_json.MappingError, mapping_to_json.yaml.YAMLError) as e:
        print(f"{os.path.join(src, 'mapping.yaml')}: {e}", file=sys.stderr)
        return 2
    with open(os.path.join(tmp, "mapping.json"), "w", encoding="utf-8") as f:
        mapping_to_json.json.dump(mapping, f, indent=1)
        f.write("\n")
    shutil.copyfile(os.path.join(src, "index.html"), os.path.join(tmp, "index.html"))
    esbuild = os.path.join(bin_dir, "node_modules", "esbuild", "bin", "esbuild")
    env = dict(os.environ, NODE_PATH=os.path.join(bin_dir, "node_modules"))
    # bin/esbuild is the native binary once esbuild's install script ran, else a node script
    # with a shebang: executable either way (PATH gets node for the latter).
    env["PATH"] = os.path.dirname(a.node) + os.pathsep + env.get("PATH", "")
    r = subprocess.run([esbuild, os.path.join(src, "src", "main.js"), "--bundle",
                        "--format=iife", "--target=es2020", "--minify", "--legal-comments=none",
                        "--log-level=warning", f"--outfile={os.path.join(tmp, 'station.js')}"],
                       env=env)
    if r.returncode != 0:
        return 1
    dist = os.path.join(bin_dir, "dist")
    shutil.rmtree(dist, ignore_errors=True)
    os.replace(tmp, dist)
    with open(os.path.join(bin_dir, "station.stamp"), "w") as f:
        f.write("built\n")
    print(f"pilot station: {dist} ({os.path.getsize(os.path.join(dist, 'station.js')) // 1024} KiB bundle)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
