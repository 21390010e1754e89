#!/usr/bin/env bash
# Parity of the ZT-normed pair scores with the numpy reference, by
# hand, not in CI: HDM05 fold 0 (performer bd held out, 225 training clips, 62 test clips),
# configuration V with linear CLAFIC and with the RBF kernel, on both sides. numpy's
# Scorer (explore.py, imported unchanged) gives each query pair's ZT-normed score of every
# test clip; buyofu gives the same values as `search --explain` "normalised". Prints the
# correlation per (query, pair) column over the test clips, for one clip
# (HDM_bd_grabHighR_001_120) and per query.
#
#   benches/parity/parity_zt.sh [WORKDIR]
#
# Needs a release build, numpy (pip install numpy) and ../shared (or $SHARED).
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
export BUYOFU_BIN="${BUYOFU_BIN:-$here/target/release/buyofu}"
export SHARED="${SHARED:-$here/../shared}"
export WORK="${1:-/tmp/buyofu-parity-zt}"
[ -x "$BUYOFU_BIN" ] || { echo "no $BUYOFU_BIN: run cargo build --release" >&2; exit 1; }
mkdir -p "$WORK"
amc="$SHARED/data/hdm05/amc"
db="$WORK/rbf.db"
rm -f "$WORK"/*.db "$WORK"/*.db-*
"$BUYOFU_BIN" --db "$db" import --dataset hdm05 --collection test "$amc"/HDM_bd_* > /dev/null 2>&1
find "$amc" -name '*.amc' ! -name 'HDM_bd_*' -print0 | sort -z \
    | xargs -0 "$BUYOFU_BIN" --db "$db" import --dataset hdm05 --collection train > /dev/null 2>&1
cp "$db" "$WORK/linear.db"
"$BUYOFU_BIN" --db "$db" train --from train --part whole > /dev/null
"$BUYOFU_BIN" --db "$WORK/linear.db" train --from train --part whole --kernel linear > /dev/null
python3 "$here/benches/parity/np_zt.py"
python3 "$here/benches/parity/compare.py"
