#!/usr/bin/env bash
# Scale script, run by hand, not in CI: builds the synthetic library
# (synth 33 performers x 60 takes = 10^4 labelled motions), then times import,
# train and segment with /usr/bin/time -v, and prints wall time, CPU time, peak
# memory (max RSS), file size and bytes per candidate.
#
#   benches/scale.sh [WORKDIR] [PERFORMERS] [TAKES]
#
# Needs a release build (cargo build --release) and /usr/bin/time
# (apt-get install time). WORKDIR defaults to /tmp/buyofu-scale; it is reused
# (the synth folder is kept between runs, the database is rebuilt).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="${BUYOFU_BIN:-$here/target/release/buyofu}"
work="${1:-/tmp/buyofu-scale}"
performers="${2:-33}"
takes="${3:-60}"
[ -x "$bin" ] || { echo "no $bin: run cargo build --release" >&2; exit 1; }
[ -x /usr/bin/time ] || { echo "no /usr/bin/time: apt-get install time" >&2; exit 1; }
mkdir -p "$work"
cd "$work"
data="synth-$performers-$takes"
if [ ! -f "$data/labels.tsv" ]; then
    "$bin" synth --out "$data" --seed 7 --performers "$performers" --takes "$takes" >/dev/null
fi
db="$work/scale.db"
rm -f "$db" "$db-wal" "$db-shm"

# run NAME CMD...: runs CMD under /usr/bin/time -v, keeps its JSON and the figures.
run() {
    local name="$1"; shift
    /usr/bin/time -v -o "$name.time" "$@" >"$name.json"
    local wall user sys rss
    wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$name.time")
    user=$(sed -n 's/.*User time (seconds): //p' "$name.time")
    sys=$(sed -n 's/.*System time (seconds): //p' "$name.time")
    rss=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$name.time")
    local bytes
    bytes=$(( $(stat -c %s "$db") + $( [ -f "$db-wal" ] && stat -c %s "$db-wal" || echo 0) ))
    awk -v n="$name" -v w="$wall" -v u="$user" -v s="$sys" -v r="$rss" -v b="$bytes" \
        'BEGIN { printf "%-8s wall %9s  cpu %7.1f s  peak %7.1f MB  file %8.1f MB\n", n, w, u + s, r / 1024, b / 1048576 }'
    head -c 300 "$name.json"; echo
}

run import "$bin" --db "$db" import --json --labels "$data/labels.tsv" "$data"
run train "$bin" --db "$db" train --json
run segment "$bin" --db "$db" segment --json
candidates=$(python3 -c 'import json,sys; print(json.load(open("segment.json"))["candidates"])')
took=$(python3 -c 'import json,sys; print(json.load(open("segment.json"))["took_ms"])')
bytes=$(( $(stat -c %s "$db") + $( [ -f "$db-wal" ] && stat -c %s "$db-wal" || echo 0) ))
python3 - "$candidates" "$took" "$bytes" <<'EOF'
import sys
c, took, b = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
print(f"candidates {c}  segment took_ms {took:.0f}  = {c / (took / 1e3):,.0f} candidates/s"
      f"  file {b / 2**20:.1f} MB  = {b / max(c, 1):.0f} bytes/candidate")
EOF
