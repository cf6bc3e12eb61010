#!/usr/bin/python3
"""Every published figure the calibration did not use, beside the model.

Calibration (experiments/calibrate.py) fitted three cycle-cost scales to
Table 4.1 rows 0 and 1 only. Everything here is a prediction:
  Table 4.1 variants 2-5 (box64), Table 4.2 (brain64, threshold chosen for
  variant 3's 28360 nodes), the MP-1 speedup 15.7 from 1K to 16K PEs and its
  2 frames/s at 128^3 (variant 0, trilinear), and the 16K MP-2's 73 ms at
  128^3 and 427 ms at 256^3 with octree optimisations (variant 5; the
  published runs used other data, we use the box).
Prints one table (prediction, published, error) and writes
results/predictions.{md,json}. Target: within 15 % on each total time of
Tables 4.1 and 4.2.

Usage: experiments/predictions.py [--views "RX,RY,RZ;..."] [--skip-large]
"""
import argparse
import json
import os
import sys

import settings
from pwsim_run import ROOT, guard, platform, render, tables

PAPER = json.load(open(os.path.join(ROOT, "experiments", "paper_tables.json")))
PUB = settings.PUBLISHED


def table_rows(vol, views):
    """The rows of Table 4.1 or 4.2 the calibration did not use, by variant."""
    t = tables(platform(settings.PAPER_MACHINE), vol, settings.PREDICTED_TABLE_VARIANTS[vol],
               settings.TABLE_THRESHOLD[vol], views)
    return {r["variant"]: r for r in t["rows"]}


def total(machine, vol, variant):
    rep, _ = render(["--platform", platform(machine), "--volume", vol, "--variant", variant, "--view", settings.VIEW,
                     "--no-reference"])
    return rep["time_s"]["total"]


def predict(views, skip_large):
    rows = []

    def add(what, model, published, unit="s", table=False):
        err = 100.0 * (model - published) / published
        rows.append({"what": what, "model": model, "published": published, "unit": unit, "error_pct": err,
                     "target_15pct": table, "met": (abs(err) <= 15) if table else None})

    for vol, name in zip(settings.VOLUMES, ("Table 4.1", "Table 4.2")):
        got = table_rows(vol, views)
        for v in settings.PREDICTED_TABLE_VARIANTS[vol].split(","):
            add("%s variant %s total" % (name, v), got[v]["total_s"], PAPER[vol][v]["total_s"], table=True)
    t1k = total(settings.MP1_SMALL, settings.MP1_VOLUME, settings.MP1_VARIANT)
    t16k = total(settings.MP1_LARGE, settings.MP1_VOLUME, settings.MP1_VARIANT)
    add("MP-1 speedup 1K -> 16K PEs (128^3, variant 0)", t1k / t16k, PUB["mp1_speedup_1k_16k"], unit="x")
    add("MP-1 16K, 128^3, variant 0: frames/s", 1.0 / t16k, PUB["mp1_16k_128_frames_per_s"], unit="frames/s")
    add("MP-2 16K, 128^3, variant 5", total(settings.LARGE_MACHINE, "box128", "5"), PUB["mp2_16k_128_v5_s"])
    if not skip_large:
        add("MP-2 16K, 256^3, variant 5", total(settings.LARGE_MACHINE, "box256", "5"), PUB["mp2_16k_256_v5_s"])
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--views", default=settings.views_arg())
    ap.add_argument("--skip-large", action="store_true", help="skip the 256^3 run on 16K PEs")
    ap.add_argument("--out", default=os.path.join(ROOT, "results"))
    args = ap.parse_args()
    rows = predict(args.views, args.skip_large)
    lines = ["| prediction | model | published | error |", "|---|---|---|---|"]
    for r in rows:
        lines.append("| %s | %.4g %s | %.4g %s | %+.1f %%%s |" % (
            r["what"], r["model"], r["unit"], r["published"], r["unit"], r["error_pct"],
            "" if r["met"] is None else (" (within 15 %)" if r["met"] else " (MISSED 15 %)")))
    text = "\n".join(lines) + "\n"
    print(text)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "predictions.md"), "w") as f:
        f.write("<!-- experiments/predictions.py; calibration: platforms/calibration.json -->\n" + text)
    with open(os.path.join(args.out, "predictions.json"), "w") as f:
        json.dump(rows, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(guard(main))
