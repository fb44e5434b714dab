#!/usr/bin/env bash
# build_images.sh BUILD_DIR [--tag IMAGE] [--rootfs-only DIR]
# Builds the trustfly service image without any registry: assembles a root filesystem with the
# five service executables of BUILD_DIR (services/<svc>/node/trustfly-<svc>), every shared
# library they load (ldd, dynamic loader included), the mission configs and the QoS profiles,
# then `podman build`s it FROM scratch (Containerfile next to this script).
#   --tag IMAGE        image name (default localhost/trustfly:latest)
#   --rootfs-only DIR  write the root filesystem to DIR and stop (no podman needed)
# One image holds all five services: they share all but ~5 MB of their ~40 MB of libraries (Fast
# DDS, OpenSSL, OctoMap, FCL, yaml-cpp, libstdc++), so five images would store the same bytes five
# times, and one image guarantees that services started together run the same library versions.
# A container picks its service by command (see README.md and trustfly-pod.yaml).
# Needs root (rootful podman; see containers.conf) and podman + runc (orchestration/trustfly setup).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
services=(sim perception trust planner operator)

usage() { sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[[ $# -ge 1 && $1 != --* ]] || usage
build_dir=$(cd "$1" && pwd) || { echo "build_images.sh: no build directory '$1'" >&2; exit 2; }
shift
tag=localhost/trustfly:latest
rootfs_only=""
while [[ $# -gt 0 ]]; do
  case $1 in
    --tag) tag=${2:?--tag needs a value}; shift 2 ;;
    --rootfs-only) rootfs_only=${2:?--rootfs-only needs a directory}; shift 2 ;;
    *) echo "build_images.sh: unknown argument $1" >&2; usage ;;
  esac
done

binaries=()
for svc in "${services[@]}"; do
  bin="$build_dir/services/$svc/node/trustfly-$svc"
  if [[ ! -x $bin || ! -s $bin ]]; then
    echo "build_images.sh: $bin is missing; build it first:" >&2
    echo "  cmake --build $build_dir --target trustfly-$svc" >&2
    exit 2
  fi
  binaries+=("$bin")
done

if [[ -n $rootfs_only ]]; then
  mkdir -p "$rootfs_only"
  context=""
  rootfs=$(cd "$rootfs_only" && pwd)
else
  command -v podman >/dev/null || { echo "build_images.sh: podman missing (orchestration/trustfly setup installs it)" >&2; exit 2; }
  context=$(mktemp -d "${TMPDIR:-/tmp}/trustfly-image.XXXXXX")
  trap 'rm -rf "$context"' EXIT
  rootfs="$context/rootfs"
fi

# Merged /usr like Debian 12: /bin, /lib, /lib64 are links into /usr, so every path ldd prints
# (/lib/x86_64-linux-gnu/..., /lib64/ld-linux-x86-64.so.2) is valid inside the image too.
mkdir -p "$rootfs"/usr/{bin,lib,lib64} "$rootfs"/{etc,tmp,out,dev,proc,sys,opt/trustfly}
chmod 1777 "$rootfs/tmp"
for d in bin lib lib64; do ln -sfn "usr/$d" "$rootfs/$d"; done

# Shared libraries: the union of what the five executables resolve to on this machine.
libs=$(for bin in "${binaries[@]}"; do
  if ldd "$bin" | grep -q 'not found'; then
    echo "build_images.sh: $bin has unresolved libraries:" >&2; ldd "$bin" | grep 'not found' >&2
    exit 3
  fi
  ldd "$bin" | grep -o '/[^ ]*'
done | sort -u)
[[ -n $libs ]] || { echo "build_images.sh: ldd found no libraries" >&2; exit 3; }
grep -q 'ld-linux' <<<"$libs" || { echo "build_images.sh: no dynamic loader in ldd output" >&2; exit 3; }
for lib in $libs; do
  dest="$rootfs/${lib#/}"
  mkdir -p "$(dirname "$dest")"
  cp -L "$lib" "$dest"   # the file itself, under the name the loader asks for
done
for bin in "${binaries[@]}"; do install -m 0755 "$bin" "$rootfs/usr/bin/"; done

# Configs at the same relative paths as in the repository: the services take --root /opt/trustfly
# (loadMissionConfigs), the planner and operator also --config, and DDS reads
# TRUSTFLY_QOS_PROFILES (set in the Containerfile).
for cfg in simulator/config services/*/config orchestration/qos; do
  for dir in "$root"/$cfg; do
    rel=${dir#"$root"/}
    mkdir -p "$rootfs/opt/trustfly/$rel"
    cp -R "$dir"/. "$rootfs/opt/trustfly/$rel/"
  done
done
# Minimal identity files: some libraries look the current user up, and podman replaces hosts.
printf 'root:x:0:0:root:/root:/usr/bin/false\n' > "$rootfs/etc/passwd"
printf 'root:x:0:\n' > "$rootfs/etc/group"

size=$(du -sh "$rootfs" | cut -f1)
nlibs=$(wc -w <<<"$libs")
if [[ -n $rootfs_only ]]; then
  echo "build_images.sh: root filesystem in $rootfs ($size, ${#binaries[@]} services, $nlibs libraries)"
  exit 0
fi

export CONTAINERS_CONF=${CONTAINERS_CONF:-$here/containers.conf}
previous=$(podman image inspect -f '{{.Id}}' "$tag" 2>/dev/null || true)
# --layers=false: no intermediate images are left behind (nothing to cache from scratch anyway).
podman build --pull=never --layers=false --quiet -f "$here/Containerfile" -t "$tag" "$context" >/dev/null
current=$(podman image inspect -f '{{.Id}}' "$tag")
if [[ -n $previous && $previous != "$current" ]]; then
  podman rmi "$previous" >/dev/null 2>&1 || true  # the untagged old image, unless a container uses it
fi
echo "build_images.sh: built $tag ($size, ${#binaries[@]} services, $nlibs libraries)"
