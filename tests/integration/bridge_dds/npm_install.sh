#!/bin/sh
# Installs the independent Foxglove client's npm packages into the build tree (never into the
# source tree): npm_install.sh NPM DIR. Already installed: nothing to do. No registry reachable:
# a message and exit 0, so the JavaScript client test skips itself instead of failing.
set -u
npm=$1
dir=$2
packages="@foxglove/ws-protocol@0.8.0 @foxglove/rosmsg@5.0.5 @foxglove/rosmsg2-serialization@3.1.0 ws@8.18.0"
if [ -f "$dir/.installed" ] && [ "$(cat "$dir/.installed")" = "$packages" ]; then
  echo "npm packages already in $dir"
  exit 0
fi
mkdir -p "$dir"
[ -f "$dir/package.json" ] || echo '{"name": "trustfly-bridge-test-client", "private": true}' > "$dir/package.json"
# shellcheck disable=SC2086
if timeout 100 "$npm" install --prefix "$dir" --no-audit --no-fund --no-save $packages; then
  echo "$packages" > "$dir/.installed"
  echo "installed into $dir: $packages"
else
  echo "npm install failed (no registry?): the JavaScript client test will be skipped" >&2
fi
exit 0
