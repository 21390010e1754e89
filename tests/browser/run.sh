#!/usr/bin/env bash
# Browser test of `buyofu serve` (headless Debian Chromium over the DevTools
# protocol, Python stdlib only): a demo database, the page driven like a person
# would, screenshots under target/browser/. Needs chromium (.ci/run installs it).
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${BUYOFU_BIN:-target/release/buyofu}
[ -x "$BIN" ] || cargo build --release --locked
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
"$BIN" demo --dir "$WORK/demo" > /dev/null
timeout 240 python3 tests/browser/driver.py --bin "$BIN" --db "$WORK/demo/buyofu-demo.db" --out target/browser
