#!/usr/bin/python3
"""Regression of the key numbers against golden files, cell by cell.

  regress.py --make    runs the reduced experiments and writes golden.json
  regress.py           runs them again and compares every cell

The reduced experiments: Tables 4.1 (box64, variants 0-5, dynamic) and 4.2
(brain64, 0, 1, 3, 5) at one view on the 4096-PE MP-2 with the calibrated
platform, and the network micro-benchmarks at distance 1 on the 1024-PE
MP-1, and variants 4, 5 and dynamic on brain64 (threshold 97) at one view
on the 256-PE T3D-like and CS-2-like MIMD files (seed 1; "torus_*" cells
are the network's messages and bytes on either). Cells: node counts, maximum nodes per PE, router messages and
collisions, balancing transfers (exact: they are counts), and simulated
times (relative 1e-9: the simulation is deterministic, the tolerance only
absorbs a compiler's different rounding of the same formulas). A change
that moves any of them must regenerate the golden file with --make, in the
same commit, and say why. Never edit golden.json by hand.

The comparison is `pwsim diff --any-json` (algorithms/run/report_diff.hpp,
the same code that compares two run reports): the golden file against the
numbers of this run, with tolerance 0 for the EXACT cells and REL_TOL for
the rest; a cell in one file only fails too.
"""
import argparse
import json
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "experiments"))
from pwsim_run import diff, guard, netbench, platform, render, tables  # noqa: E402
GOLDEN = os.path.join(HERE, "golden.json")
EXACT = ["nodes", "max_nodes_per_pe", "max_nodes_per_pe_before_balancing", "router_messages", "collisions",
         "balancing_transfers", "messages", "passes", "torus_messages", "torus_bytes", "sample_records", "steals",
         "failed_probes"]
TIMES = ["rotation_s", "compositing_s", "total_s", "simulated_s"]
REL_TOL = 1e-9


def collect(pwsim):
    out = {}
    for key, vol, variants, thr in (("table_4_1", "box64", "0,1,2,3,4,5,dynamic", "0"),
                                    ("table_4_2", "brain64", "0,1,3,5", "auto")):
        rows = tables(platform("mp2-4096"), vol, variants, thr, "30,20,0", binary=pwsim)["rows"]
        out[key] = {r["variant"]: {k: r[k] for k in EXACT + TIMES if k in r} for r in rows}
    rows, _ = netbench(platform("mp1-1024"), ["--max-distance", "1", "--repeats", "4"], binary=pwsim)
    out["netbench_mp1_1024"] = {r["pattern"]: {k: r[k] for k in EXACT + TIMES if k in r} for r in rows}
    for plat in ("t3d-256", "cs2-256"):
        key = "mimd_%s_brain64" % plat.replace("-", "_")
        out[key] = {}
        for v in ("4", "5", "dynamic"):
            r, _ = render(["--platform", platform(plat), "--volume", "brain64", "--threshold", "97", "--variant", v,
                           "--view", "30,20,0", "--seed", "1", "--no-reference"], binary=pwsim)
            out[key][v] = {
                "nodes": r["nodes"]["total"], "max_nodes_per_pe": r["nodes"]["max_per_pe"],
                "torus_messages": r["network"]["messages"], "torus_bytes": r["network"]["bytes"],
                "sample_records": r["network"]["sample_records"], "steals": r["load_balancing"]["steals"],
                "failed_probes": r["load_balancing"]["failed_probes"], "rotation_s": r["time_s"]["rotation"],
                "compositing_s": r["time_s"]["compositing"], "total_s": r["time_s"]["total"]}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--make", action="store_true")
    ap.add_argument("--pwsim", help="the pwsim binary (default: $PWSIM, else build/cli/pwsim)")
    args = ap.parse_args()
    got = collect(args.pwsim)
    if args.make:
        with open(GOLDEN, "w") as f:
            json.dump({"_made_by": "tests/golden/regress.py --make", **got}, f, indent=1, sort_keys=True)
            f.write("\n")
        print("wrote", GOLDEN)
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        now, rules = os.path.join(tmp, "now.json"), os.path.join(tmp, "tolerances.json")
        with open(now, "w") as f:
            json.dump(got, f)
        with open(rules, "w") as f:
            json.dump({"_made_by": "ignore", **{"*." + k: 0 for k in EXACT}}, f)
        status, out = diff(GOLDEN, now, ["--any-json", "--rel", REL_TOL, "--tolerances", rules], binary=args.pwsim)
    sys.stdout.write(out)
    return status


if __name__ == "__main__":
    sys.exit(guard(main))
