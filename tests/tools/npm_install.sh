#!/bin/sh
# Installs a test's npm packages into the build tree (never into the source tree):
#   npm_install.sh NPM DIR NAME TIMEOUT_S PACKAGE@VERSION...
# NAME names the package.json made in DIR and the test that needs the packages. Already
# installed (the same package list): nothing to do. No registry reachable: a message and exit 0,
# so the test that needs them skips itself instead of failing.
set -u
npm=$1
dir=$2
name=$3
timeout_s=$4
shift 4
packages="$*"
if [ -f "$dir/.installed" ] && [ "$(cat "$dir/.installed")" = "$packages" ]; then
  echo "npm packages already in $dir"
  exit 0
fi
mkdir -p "$dir"
[ -f "$dir/package.json" ] || echo "{\"name\": \"$name\", \"private\": true}" > "$dir/package.json"
# shellcheck disable=SC2086
if timeout "$timeout_s" "$npm" install --prefix "$dir" --no-audit --no-fund --no-save $packages; then
  echo "$packages" > "$dir/.installed"
  echo "installed into $dir: $packages"
else
  echo "npm install failed (no registry?): $name will be skipped" >&2
fi
exit 0
