#!/usr/bin/env bash
# System packages the test suite uses beyond PyPI: luacheck (Debian `lua-check`) lints the
# generated programs; Chromium renders the HTML report in a browser test; Node.js and npm run the
# independent TypeScript MCAP reader (tests/node); socat is the bare relay bench/bench_record_throughput.py
# measures the recorder against. Idempotent; does nothing where they are installed.
set -euo pipefail
need=()
command -v luacheck >/dev/null 2>&1 || need+=(lua-check)
command -v chromium >/dev/null 2>&1 || need+=(chromium)
command -v node >/dev/null 2>&1 || need+=(nodejs)
command -v npm >/dev/null 2>&1 || need+=(npm)
command -v socat >/dev/null 2>&1 || need+=(socat)
if [ ${#need[@]} -eq 0 ]; then
  echo "system-packages: luacheck, chromium, node, npm and socat are installed; nothing to do"
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  if ! command -v sudo >/dev/null 2>&1; then
    echo "system-packages: installing ${need[*]} needs root (apt-get); run this script as root" >&2
    exit 1
  fi
  echo "system-packages: installing ${need[*]} needs root: asking sudo"
  SUDO=sudo
else
  SUDO=
fi
export DEBIAN_FRONTEND=noninteractive
echo "system-packages: apt-get update (about half a minute) ..."
$SUDO apt-get update -qq
echo "system-packages: apt-get install ${need[*]} (a minute or two: chromium is large) ..."
$SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
echo "system-packages: installed ${need[*]}"
