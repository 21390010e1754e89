#!/usr/bin/env python3
"""Regenerates the rows of the table "Current figures" in docs/evaluation.md.

For each protocol it runs `buyofu eval --dataset P --data DATA --json FILE`
(all rows and parts, seed 1, as the page says; bandai-content on the whole body
only) and prints the page's Markdown table, header first, one row a protocol:

    python3 scripts/eval_table.py                      # every protocol of the table
    python3 scripts/eval_table.py --protocol mocap6    # a subset (repeatable)
    python3 scripts/eval_table.py --from-json DIR      # format reports kept earlier

Measured by buyofu: queries, the baseline, paper and default rows (AP / RR),
the default's agreement, the `default with linear CLAFIC` row and the run time.
Not measured here, printed as the page states them: the target column (what
each protocol must reach) and the numpy reference's figures
(`../shared/reference/numpy/explore.py`, docs/method.md section 12).

The candidates protocols' default is the `fused` row (the shipped `--source
auto` ranking); `eval` reports no fused row for its linear-CLAFIC ablation, so
that cell is `-` for them. Python 3 standard library only.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

# Protocols of the table, in its order, with the flags each is run with.
PROTOCOLS = {
    "hdm05": [],
    "bandai-performer": [],
    "bandai-take": [],
    "mocap6": [],
    "concat-hdm05": [],
    "concat-bandai": [],
    "bandai-content": ["--part", "whole"],
    "mixed": [],
    # Not a row of the page's table (its figures are in the sentence below it).
    "synthetic": [],
}
DEFAULT_SET = [p for p in PROTOCOLS if p != "synthetic"]

CANDIDATES = {"mocap6", "concat-hdm05", "concat-bandai"}

# What each protocol must reach (the page's target column), not a measurement.
TARGETS = {
    "hdm05": "AP ≥ 0.95",
    "bandai-performer": "AP ≥ 0.88",
    "bandai-take": "AP ≥ 0.82",
    "mocap6": "AP ≥ 0.65, agreement ≥ 0.70",
    "concat-hdm05": "AP ≥ 0.65, agreement ≥ 0.70",
    "concat-bandai": "AP ≥ 0.65, agreement ≥ 0.70",
    "bandai-content": "mean AP ≥ 0.97, every content ≥ 0.85",
    "mixed": "none: reported, nothing tuned",
    "synthetic": "default > baseline",
}

# The numpy reference's baseline / paper / best AP (docs/method.md section 12),
# measured by that program, not by buyofu.
NUMPY = {
    "hdm05": "0.891 / 0.775 / 0.902",
    "bandai-performer": "0.342 / 0.636 / 0.795",
    "bandai-take": "0.189 / 0.284 / 0.738",
}

HEADER = (
    "| protocol | queries | baseline AP / RR | paper AP / RR | **default AP / RR** "
    "| default agreement | linear CLAFIC | target | numpy (baseline / paper / best) "
    "| run time |\n|---|---|---|---|---|---|---|---|---|---|"
)

LINEAR = "default with linear CLAFIC"


def run_eval(binary, data, protocol, seed, json_path):
    """Runs one evaluation; returns its JSON report."""
    cmd = [binary, "eval", "--dataset", protocol, "--seed", str(seed), "--json", json_path]
    if protocol != "synthetic":
        cmd += ["--data", data]
    cmd += PROTOCOLS[protocol]
    if os.path.exists(json_path):
        cmd.append("--force")
    print("running: " + " ".join(cmd), file=sys.stderr)
    t0 = time.monotonic()
    # eval prints its Markdown report on stdout; the table is built from the JSON.
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        sys.exit(f"{protocol}: buyofu eval exited {done.returncode}:\n{done.stderr}")
    print(f"{protocol}: {time.monotonic() - t0:.1f} s wall", file=sys.stderr)
    with open(json_path, encoding="utf-8") as f:
        return json.load(f)


def find(report, part, method=None, label=None):
    """The row of `part` with that method or label, or None."""
    for r in report["results"]:
        if r["part"] != part:
            continue
        if method is not None and r["method"] != method:
            continue
        if label is not None and r["label"] != label:
            continue
        return r
    return None


def ap_rr(row):
    return "-" if row is None else f"{row['ap']:.3f} / {row['rr']:.3f}"


def row_for(protocol, report):
    """The page's table row of one report."""
    seconds = f"{report['seconds']:.1f} s"
    target = TARGETS[protocol]
    numpy = NUMPY.get(protocol, "-")
    if protocol == "mixed":
        unl = next(r for r in report["results"] if r["label"].endswith("held-out unlabelled"))
        lab = next(r for r in report["results"] if r["label"].endswith("held-out labelled"))
        queries = f"{unl['queries']} ({len(unl.get('per_query_ap', {}))} distinct"
        if unl.get("cross_collection_queries") is not None:
            queries += f", {unl['cross_collection_queries']} span 2+ datasets"
        queries += ")"
        default = (
            f"**{ap_rr(unl)}** held-out unlabelled; {ap_rr(lab)} held-out labelled"
        )
        cells = [queries, "-", "-", default, "-", "-", target, numpy,
                 f"{seconds} (default method only)"]
        return "| " + " | ".join([protocol] + cells) + " |"

    base = find(report, "whole", method="baseline")
    paper = find(report, "whole", method="paper")
    if protocol in CANDIDATES:
        default = find(report, "fused", method="default")
        agreement = f"{default['agreement']:.3f}"
        linear = "-"
    else:
        default = find(report, "whole", method="default")
        agreement = "-"
        lin = find(report, "whole", label=LINEAR)
        linear = "-" if lin is None else f"{lin['ap']:.3f}"
    if default is None:
        sys.exit(f"{protocol}: the report has no default row")
    default_cell = f"**{ap_rr(default)}**"
    if protocol == "bandai-content" and default.get("per_query_ap"):
        q, ap = min(default["per_query_ap"].items(), key=lambda kv: kv[1])
        default_cell += f" (worst content `{q}` {ap:.3f})"
        seconds += " (`--part whole`)"
    cells = [str(default["queries"]), ap_rr(base), ap_rr(paper), default_cell,
             agreement, linear, target, numpy, seconds]
    return "| " + " | ".join([protocol] + cells) + " |"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--protocol", action="append", choices=list(PROTOCOLS),
                    help="a protocol to run (repeatable) [default: every row of the table]")
    ap.add_argument("--bin", default="target/release/buyofu",
                    help="the buyofu binary [default: target/release/buyofu]")
    ap.add_argument("--data", default="../shared/data",
                    help="the data folder [default: ../shared/data]")
    ap.add_argument("--seed", type=int, default=1, help="eval --seed [default: 1]")
    ap.add_argument("--json-dir", help="keep the JSON reports here (PROTOCOL.json)")
    ap.add_argument("--from-json", metavar="DIR",
                    help="format the reports DIR/PROTOCOL.json instead of running eval")
    a = ap.parse_args()
    protocols = a.protocol or DEFAULT_SET

    rows = []
    with tempfile.TemporaryDirectory(prefix="buyofu-eval-table-") as tmp:
        out_dir = a.json_dir or tmp
        if a.json_dir:
            os.makedirs(a.json_dir, exist_ok=True)
        binary = os.path.abspath(a.bin)
        data = os.path.abspath(a.data)
        for p in protocols:
            if a.from_json:
                with open(os.path.join(a.from_json, p + ".json"), encoding="utf-8") as f:
                    report = json.load(f)
            else:
                if not os.path.exists(binary):
                    sys.exit(f"{binary}: no buyofu binary (cargo build --release)")
                report = run_eval(binary, data, p, a.seed, os.path.join(out_dir, p + ".json"))
            rows.append(row_for(p, report))
    print(HEADER)
    for r in rows:
        print(r)


if __name__ == "__main__":
    main()
