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
import subprocess
import sys
import tempfile

from common import PWSIM, ROOT, platform, render

PAPER = json.load(open(os.path.join(ROOT, "experiments", "paper_tables.json")))


def tables(vol, variants, threshold, views, tmp):
    out = os.path.join(tmp, vol + ".json")
    cmd = [PWSIM, "tables", "--platform", platform("mp2-4096"), "--volume", vol, "--variants", variants,
           "--threshold", threshold, "--views", views, "--json", out]
    if subprocess.run(cmd, stdout=subprocess.DEVNULL).returncode != 0:
        raise SystemExit("predictions: pwsim tables failed")
    return {r["variant"]: r for r in json.load(open(out))["rows"]}


def total(machine, vol, variant):
    rep, _ = render(["--platform", platform(machine), "--volume", vol, "--variant", variant, "--view", "30,20,0",
                     "--no-reference"])
    return rep["time_s"]["total"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--views", default="30,20,0;45,30,15;10,60,5")
    ap.add_argument("--skip-large", action="store_true", help="skip the 256^3 run on 16K PEs")
    ap.add_argument("--out", default=os.path.join(ROOT, "results"))
    args = ap.parse_args()
    rows = []

    def add(what, model, published, unit="s", table=False):
        err = 100.0 * (model - published) / published
        rows.append({"what": what, "model": model, "published": published, "unit": unit, "error_pct": err,
                     "target_15pct": table, "met": (abs(err) <= 15) if table else None})

    with tempfile.TemporaryDirectory() as tmp:
        t41 = tables("box64", "2,3,4,5", "0", args.views, tmp)
        for v in "2345":
            add("Table 4.1 variant %s total" % v, t41[v]["total_s"], PAPER["box64"][v]["total_s"], table=True)
        t42 = tables("brain64", "0,1,3,5", "auto", args.views, tmp)
        for v in "0135":
            add("Table 4.2 variant %s total" % v, t42[v]["total_s"], PAPER["brain64"][v]["total_s"], table=True)
    t1k = total("mp1-1024", "box128", "0")
    t16k = total("mp1-16384", "box128", "0")
    add("MP-1 speedup 1K -> 16K PEs (128^3, variant 0)", t1k / t16k, 15.7, unit="x")
    add("MP-1 16K, 128^3, variant 0: frames/s", 1.0 / t16k, 2.0, unit="frames/s")
    add("MP-2 16K, 128^3, variant 5", total("mp2-16384", "box128", "5"), 0.073)
    if not args.skip_large:
        add("MP-2 16K, 256^3, variant 5", total("mp2-16384", "box256", "5"), 0.427)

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
    sys.exit(main())
