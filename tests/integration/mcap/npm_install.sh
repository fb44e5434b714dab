#!/bin/sh
# Installs the independent MCAP reader's npm packages into the build tree (never into the source
# tree): npm_install.sh NPM DIR. Already installed: nothing to do. No registry reachable: a
# message and exit 0, so the reader test skips itself instead of failing.
set -u
npm=$1
dir=$2
packages="@mcap/core@2.2.2 @foxglove/wasm-zstd@1.0.1 @foxglove/wasm-lz4@1.0.2 @foxglove/rosmsg@5.0.5 @foxglove/rosmsg2-serialization@3.1.0"
if [ -f "$dir/.installed" ] && [ "$(cat "$dir/.installed")" = "$packages" ]; then
  echo "npm packages already in $dir"
  exit 0
fi
mkdir -p "$dir"
[ -f "$dir/package.json" ] || echo '{"name": "trustfly-mcap-test-reader", "private": true}' > "$dir/package.json"
# shellcheck disable=SC2086
if timeout 100 "$npm" install --prefix "$dir" --no-audit --no-fund --no-save $packages; then
  echo "$packages" > "$dir/.installed"
  echo "installed into $dir: $packages"
else
  echo "npm install failed (no registry?): the MCAP reader test will be skipped" >&2
fi
exit 0
