#!/usr/bin/env bash
# build_worker_image.sh BUILD_DIR [--tag IMAGE] [--rootfs-only DIR]
# Builds the Dask worker image for `trustfly experiment|sweep --cluster tcp://...` without any
# registry: a root filesystem with Debian's python3-distributed (the files of it and of every
# package it depends on, as installed on this machine), the mission binary of BUILD_DIR with
# the shared libraries it loads, and the config files it reads, then `podman build`s it FROM
# scratch (Containerfile.worker next to this script). Entrypoint: `dask worker`.
#   --tag IMAGE        image name (default localhost/trustfly-worker:latest)
#   --rootfs-only DIR  write the root filesystem to DIR and stop (no podman needed)
# The driver checks that a worker has its build at its paths (sha256 of the binary and of the
# config files, docs/cluster.md), so the image holds them at the absolute paths of this
# machine: BUILD_DIR/services/mission/trustfly-mission and the checkout's simulator/config,
# services/*/config. A driver on a machine with the same checkout and build at those paths
# can use workers run from this image.
# Needs root (rootful podman; see containers.conf), podman + runc, python3-distributed.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)

usage() { sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[[ $# -ge 1 && $1 != --* ]] || usage
build_dir=$(cd "$1" && pwd) || { echo "build_worker_image.sh: no build directory '$1'" >&2; exit 2; }
shift
tag=localhost/trustfly-worker:latest
rootfs_only=""
while [[ $# -gt 0 ]]; do
  case $1 in
    --tag) tag=${2:?--tag needs a value}; shift 2 ;;
    --rootfs-only) rootfs_only=${2:?--rootfs-only needs a directory}; shift 2 ;;
    *) echo "build_worker_image.sh: unknown argument $1" >&2; usage ;;
  esac
done

mission="$build_dir/services/mission/trustfly-mission"
if [[ ! -x $mission || ! -s $mission ]]; then
  echo "build_worker_image.sh: $mission is missing; build it first:" >&2
  echo "  cmake --build $build_dir --target trustfly-mission" >&2
  exit 2
fi
dpkg-query -W -f='${Status}\n' python3-distributed 2>/dev/null | grep -q 'install ok installed' ||
  { echo "build_worker_image.sh: python3-distributed is not installed (orchestration/trustfly setup)" >&2; exit 2; }

if [[ -n $rootfs_only ]]; then
  mkdir -p "$rootfs_only"
  context=""
  rootfs=$(cd "$rootfs_only" && pwd)
else
  command -v podman >/dev/null || { echo "build_worker_image.sh: podman missing (orchestration/trustfly setup installs it)" >&2; exit 2; }
  context=$(mktemp -d "${TMPDIR:-/tmp}/trustfly-worker-image.XXXXXX")
  trap 'rm -rf "$context"' EXIT
  rootfs="$context/rootfs"
fi

# Merged /usr like Debian 12: /bin, /sbin, /lib, /lib64 are links into /usr.
mkdir -p "$rootfs"/usr/{bin,sbin,lib,lib64} "$rootfs"/{etc,tmp,dev,proc,sys}
chmod 1777 "$rootfs/tmp"
for d in bin sbin lib lib64; do ln -sfn "usr/$d" "$rootfs/$d"; done

# Python and Dask: every file (and link) of python3-distributed and the packages it depends on,
# recursively, as installed here; not their documentation. The byte code Debian compiled at
# install time goes along, so a worker does not compile the sources at every start. Paths of
# the merged folders (/lib/... = /usr/lib/...) are taken under /usr.
# python3-lz4 too when this machine has it: Dask compresses its messages with lz4 wherever it
# is importable, and a worker without it could not read them.
roots=python3-distributed
dpkg-query -W -f='${Status}\n' python3-lz4 2>/dev/null | grep -q 'install ok installed' &&
  roots="$roots python3-lz4"
# shellcheck disable=SC2086
packages=$(apt-cache depends --recurse --installed --no-recommends --no-suggests \
             --no-conflicts --no-breaks --no-replaces --no-enhances $roots |
           grep -v '^ ' | sort -u)
[[ -n $packages ]] || { echo "build_worker_image.sh: no dependencies of python3-distributed found" >&2; exit 3; }
# shellcheck disable=SC2086
dpkg-query -L $packages 2>/dev/null | python3 -c '
import glob, os, re, sys
skip = re.compile(r"^/usr/share/(doc|man|info|locale|lintian|bug)/|^/etc/(cron|logrotate)")
out = set()
for line in sys.stdin:
    path = re.sub(r"^/(bin|sbin|lib|lib64)/", r"/usr/\1/", line.strip())
    if not path.startswith("/") or skip.match(path) or os.path.isdir(path):
        continue
    if os.path.isfile(path) or os.path.islink(path):
        out.add(path[1:])
        if path.endswith(".py"):
            d, base = os.path.split(path)
            out.update(p[1:] for p in glob.glob(f"{d}/__pycache__/{base[:-3]}.cpython-*.pyc"))
print("\n".join(sorted(out)))' > "${context:-$rootfs}/files.txt"
tar -C / --no-recursion -cf - -T "${context:-$rootfs}/files.txt" | tar -C "$rootfs" -xf -
rm -f "$rootfs/files.txt"
[[ -x $rootfs/usr/bin/python3 && -x $rootfs/usr/bin/dask ]] ||
  { echo "build_worker_image.sh: python3 or dask missing from the root filesystem" >&2; exit 3; }

# The mission binary at its path on this machine, with every shared library it resolves to.
if ldd "$mission" | grep -q 'not found'; then
  echo "build_worker_image.sh: $mission has unresolved libraries:" >&2; ldd "$mission" | grep 'not found' >&2
  exit 3
fi
libs=$(ldd "$mission" | grep -o '/[^ ]*' | sort -u)
grep -q 'ld-linux' <<<"$libs" || { echo "build_worker_image.sh: no dynamic loader in ldd output" >&2; exit 3; }
for lib in $libs; do
  dest="$rootfs/${lib#/}"
  # One the packages brought is kept: it may be a link, absolute, that points out of rootfs here.
  [[ -e $dest || -L $dest ]] && continue
  mkdir -p "$(dirname "$dest")"
  cp -L "$lib" "$dest"
done
mkdir -p "$rootfs$(dirname "$mission")"
install -m 0755 "$mission" "$rootfs$mission"

# The config files the binary reads (--root: the checkout), at the checkout's path.
for cfg in simulator/config services/*/config; do
  for dir in "$root"/$cfg; do
    mkdir -p "$rootfs$dir"
    cp -R "$dir"/. "$rootfs$dir/"
  done
done
printf 'root:x:0:0:root:/root:/usr/bin/false\n' > "$rootfs/etc/passwd"
printf 'root:x:0:\n' > "$rootfs/etc/group"
mkdir -p "$rootfs/root"

size=$(du -sh "$rootfs" | cut -f1)
npackages=$(wc -w <<<"$packages")
if [[ -n $rootfs_only ]]; then
  echo "build_worker_image.sh: root filesystem in $rootfs ($size, $npackages packages, $mission)"
  exit 0
fi

export CONTAINERS_CONF=${CONTAINERS_CONF:-$here/containers.conf}
previous=$(podman image inspect -f '{{.Id}}' "$tag" 2>/dev/null || true)
podman build --pull=never --layers=false --quiet -f "$here/Containerfile.worker" \
  --label "org.trustfly.mission=$mission" --label "org.trustfly.root=$root" \
  -t "$tag" "$context" >/dev/null
current=$(podman image inspect -f '{{.Id}}' "$tag")
if [[ -n $previous && $previous != "$current" ]]; then
  podman rmi "$previous" >/dev/null 2>&1 || true  # the untagged old image, unless a container uses it
fi
echo "build_worker_image.sh: built $tag ($size, $npackages packages; mission $mission, configs under $root)"
