#!/usr/bin/python3
"""Regression of the key numbers against golden files, cell by cell.

  regress.py                   runs the reduced experiments and compares every cell
  regress.py --make            the same, then writes golden.json: new cells are
                               added; a changed or vanished existing cell is
                               refused unless named by --allow CELL (a glob over
                               the dotted cell names, e.g. 'table_4_1.*.total_s')

The reduced experiments: Tables 4.1 (box64, variants 0-5, dynamic) and 4.2
(brain64, 0, 1, 3, 5) at one view on the 4096-PE MP-2 with the calibrated
platform, Table 4.1's variants 0, 3, 5, dynamic at a second view
(10, 60, 5), pre-compositing (precomposite, precomposite-5 on box64), one
frame on the 16384-PE MP-2 (box64, variant 0), one frame with the
reference fidelity on the 1024-PE MP-1 (box64, variant 0), the network
micro-benchmarks at distance 1 on the 1024-PE MP-1 and on the 4096-PE MP-2
(the README's random row: 118.6 us, 38 passes, 2035 collisions), and
variants 4, 5 and dynamic on brain64 (threshold 97) at one view on the
256-PE T3D-like and CS-2-like MIMD files (seed 1; "torus_*" cells are the
network's messages and bytes on either). Cells: node counts, maximum nodes
per PE, router messages and collisions, balancing transfers,
pre-compositing sends (exact: they are counts), simulated times and image
metrics against the ray caster and variant 0 (relative 1e-9: the
simulation is deterministic, the tolerance only absorbs a compiler's
different rounding of the same formulas). A change that moves any of them
must regenerate the golden file with --make --allow CELL..., in the same
commit, and say why. Never edit golden.json by hand.

The comparison is `pwsim diff --any-json` (algorithms/run/report_diff.hpp,
the same code that compares two run reports): the golden file against the
numbers of this run, with tolerance 0 for the EXACT cells and REL_TOL for
the rest; a cell in one file only fails too (and is listed by name first).
"""
import argparse
import fnmatch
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
         "failed_probes", "sends", "sends_without", "pieces_max"]
TIMES = ["rotation_s", "compositing_s", "total_s", "simulated_s"]
# Image metrics of `pwsim tables` rows (8-bit RMSE and PSNR) and of a run
# report's image section (float differences).
IMAGE = ["rmse_vs_raycaster", "psnr_db_vs_raycaster", "rmse_vs_variant0", "psnr_db_vs_variant0",
         "max_abs_diff_float_vs_reference", "rmse_float_vs_reference"]
REL_TOL = 1e-9


def frame_cells(r):
    """The cells of one run report (SIMD)."""
    out = {"nodes": r["nodes"]["total"], "max_nodes_per_pe": r["nodes"]["max_per_pe"],
           "router_messages": r["router"]["messages"], "collisions": r["router"]["collisions"],
           "rotation_s": r["time_s"]["rotation"], "compositing_s": r["time_s"]["compositing"],
           "total_s": r["time_s"]["total"]}
    for k in ("max_abs_diff_float_vs_reference", "rmse_float_vs_reference"):
        if k in r.get("image", {}):
            out[k] = r["image"][k]
    return out


def collect(pwsim):
    out = {}
    keys = EXACT + TIMES + IMAGE
    for key, vol, variants, thr, view in (("table_4_1", "box64", "0,1,2,3,4,5,dynamic", "0", "30,20,0"),
                                          ("table_4_2", "brain64", "0,1,3,5", "auto", "30,20,0"),
                                          ("table_4_1_view_10_60_5", "box64", "0,3,5,dynamic", "0", "10,60,5")):
        rows = tables(platform("mp2-4096"), vol, variants, thr, view, binary=pwsim)["rows"]
        out[key] = {r["variant"]: {k: r[k] for k in keys if k in r} for r in rows}
    for key, plat in (("netbench_mp1_1024", "mp1-1024"), ("netbench_mp2_4096", "mp2-4096")):
        rows, _ = netbench(platform(plat), ["--max-distance", "1", "--repeats", "4" if plat == "mp1-1024" else "0"],
                           binary=pwsim)
        out[key] = {r["pattern"]: {k: r[k] for k in keys if k in r} for r in rows}
    out["precompositing_mp2_4096_box64"] = {}
    for v in ("precomposite", "precomposite-5"):
        r, _ = render(["--platform", platform("mp2-4096"), "--volume", "box64", "--variant", v, "--view", "30,20,0"],
                      binary=pwsim)
        cells = frame_cells(r)
        pc = r["precompositing"]
        cells.update({"sends": pc["sends"], "sends_without": pc["sends_without"], "pieces_max": pc["pieces_max"]})
        out["precompositing_mp2_4096_box64"][v] = cells
    r, _ = render(["--platform", platform("mp2-16384"), "--volume", "box64", "--view", "30,20,0"], binary=pwsim)
    out["mp2_16384_box64"] = {"0": frame_cells(r)}
    r, _ = render(["--platform", platform("mp1-1024"), "--volume", "box64", "--view", "30,20,0", "--fidelity",
                   "reference", "--no-reference"], binary=pwsim)
    out["fidelity_reference_mp1_1024_box64"] = {"0": frame_cells(r)}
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


def flatten(d, prefix=""):
    """{"a": {"b": 1}} -> {"a.b": 1}: the cells by dotted name."""
    out = {}
    for k, v in d.items():
        name = prefix + k
        if isinstance(v, dict):
            out.update(flatten(v, name + "."))
        else:
            out[name] = v
    return out


def unflatten(cells):
    out = {}
    for name, v in cells.items():
        node = out
        *path, leaf = name.split(".")
        for p in path:
            node = node.setdefault(p, {})
        node[leaf] = v
    return out


def same(name, a, b):
    """Whether a cell keeps its value: exact for EXACT cells and non-numbers,
    REL_TOL relative for the rest (the check's own tolerances)."""
    if name.rsplit(".", 1)[-1] in EXACT or not all(isinstance(x, (int, float)) for x in (a, b)):
        return a == b
    return abs(a - b) <= REL_TOL * max(abs(a), abs(b))


def make(got, allow):
    """Writes golden.json from this run, guarded: prints every cell that is
    added, changed or gone; refuses (status 1, file untouched) when a
    changed or vanished cell matches no --allow glob."""
    old = {}
    if os.path.exists(GOLDEN):
        with open(GOLDEN) as f:
            old = json.load(f)
        old.pop("_made_by", None)
    before, now = flatten(old), flatten(got)
    added = sorted(set(now) - set(before))
    gone = sorted(set(before) - set(now))
    changed = sorted(n for n in set(now) & set(before) if not same(n, before[n], now[n]))
    allowed = lambda n: any(fnmatch.fnmatchcase(n, g) for g in allow)  # noqa: E731
    for n in added:
        print("added   %s = %r" % (n, now[n]))
    for n in changed:
        print("changed %s: %r -> %r%s" % (n, before[n], now[n], "" if allowed(n) else "   (not allowed)"))
    for n in gone:
        print("gone    %s (was %r)%s" % (n, before[n], "" if allowed(n) else "   (not allowed)"))
    refused = [n for n in changed + gone if not allowed(n)]
    if refused:
        print("refused: %d existing cell(s) would change or vanish; name them with --allow CELL (globs ok) "
              "if the change is meant, and say why in the commit. %s not written." % (len(refused), GOLDEN))
        return 1
    # Unchanged cells keep their golden values (no churn from rounding).
    cells = {n: (before[n] if n in before and n not in changed else v) for n, v in now.items()}
    with open(GOLDEN, "w") as f:
        json.dump({"_made_by": "tests/golden/regress.py --make", **unflatten(cells)}, f, indent=1, sort_keys=True)
        f.write("\n")
    print("wrote %s: %d cells (%d added, %d changed, %d gone, %d unchanged)"
          % (GOLDEN, len(cells), len(added), len(changed), len(gone), len(cells) - len(added) - len(changed)))
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--make", action="store_true", help="write golden.json (guarded: see --allow)")
    ap.add_argument("--allow", action="append", default=[], metavar="CELL",
                    help="with --make: an existing cell (dotted name, globs ok) that may change or vanish")
    ap.add_argument("--pwsim", help="the pwsim binary (default: $PWSIM, else build/cli/pwsim)")
    args = ap.parse_args()
    if args.allow and not args.make:
        ap.error("--allow goes with --make")
    got = collect(args.pwsim)
    if args.make:
        return make(got, args.allow)
    with open(GOLDEN) as f:
        golden = json.load(f)
    golden.pop("_made_by", None)
    missing = sorted(set(flatten(got)) - set(flatten(golden)))
    if missing:
        print("cells of this run the golden file lacks (regress.py --make adds them): " + ", ".join(missing))
    with tempfile.TemporaryDirectory() as tmp:
        now, rules = os.path.join(tmp, "now.json"), os.path.join(tmp, "tolerances.json")
        with open(now, "w") as f:
            json.dump(got, f)
        with open(rules, "w") as f:
            json.dump({"_made_by": "ignore", **{"*." + k: 0 for k in EXACT}}, f)
        status, out = diff(GOLDEN, now, ["--any-json", "--rel", REL_TOL, "--tolerances", rules], binary=args.pwsim)
    sys.stdout.write(out)
    return 1 if missing else status


if __name__ == "__main__":
    sys.exit(guard(main))
