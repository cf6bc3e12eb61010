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
"""
import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "experiments"))
from pwsim_run import guard, netbench, platform, render, tables  # noqa: E402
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
    want = json.load(open(GOLDEN))
    bad = checked = 0
    for table, rows in want.items():
        if table.startswith("_"):
            continue
        for row, cells in rows.items():
            for k, v in cells.items():
                g = got.get(table, {}).get(row, {}).get(k)
                checked += 1
                ok = g is not None and (g == v if k in EXACT else abs(g - v) <= REL_TOL * max(abs(v), 1e-300))
                if not ok:
                    bad += 1
                    print("MISMATCH %s / %s / %s: golden %r, now %r" % (table, row, k, v, g))
    print("%d passed, %d failed" % (checked - bad, bad))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(guard(main))
