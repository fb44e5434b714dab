#!/bin/sh
# Installs the browser driver (puppeteer-core: no browser download, it drives Debian's chromium)
# into the build tree, never the source tree: npm_install.sh NPM DIR. Already installed: nothing
# to do. No registry reachable: a message and exit 0, so the station test skips itself.
set -u
npm=$1
dir=$2
packages="puppeteer-core@25.16.0"
if [ -f "$dir/.installed" ] && [ "$(cat "$dir/.installed")" = "$packages" ]; then
  echo "npm packages already in $dir"
  exit 0
fi
mkdir -p "$dir"
[ -f "$dir/package.json" ] || echo '{"name": "trustfly-pilot-station-test", "private": true}' > "$dir/package.json"
# shellcheck disable=SC2086
if timeout 200 "$npm" install --prefix "$dir" --no-audit --no-fund --no-save $packages; then
  echo "$packages" > "$dir/.installed"
  echo "installed into $dir: $packages"
else
  echo "npm install failed (no registry?): the pilot station test will be skipped" >&2
fi
exit 0
