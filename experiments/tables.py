#!/usr/bin/python3
"""Tables 4.1 (box64) and 4.2 (brain64) of the paper, and Figures 4.1 and 4.2.

Runs `pwsim tables` for both volumes on the 4096-PE MP-2 and writes, into
results/ (or --out):
  table_4_1.md, .csv, .json   box64, variants 0-5 and dynamic, threshold 0
  table_4_2.md, .csv, .json   brain64, variants 0, 1, 3, 5 and dynamic, with the
                              threshold that puts variant 3 nearest the paper's
                              28360 nodes (printed in the table's first line)
  figures/                    heat maps of nodes per PE before and after
                              balancing (Figure 4.1), each variant's image and
                              its difference from variant 0 x 8 (Figure 4.2)
The published values are printed beside ours (experiments/paper_tables.json).

Usage: experiments/tables.py [--out DIR] [--views "RX,RY,RZ;..."] [--platform NAME]
"""
import argparse
import os
import subprocess
import sys

from common import PWSIM, ROOT, platform


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "results"))
    ap.add_argument("--views", default="30,20,0;45,30,15;10,60,5")
    ap.add_argument("--platform", default="mp2-4096")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    figures = os.path.join(args.out, "figures")
    paper = os.path.join(ROOT, "experiments", "paper_tables.json")
    runs = [("table_4_1", "box64", "0,1,2,3,4,5,dynamic", "0"),
            ("table_4_2", "brain64", "0,1,3,5,dynamic", "auto")]
    for name, vol, variants, threshold in runs:
        stem = os.path.join(args.out, name)
        cmd = [PWSIM, "tables", "--platform", platform(args.platform), "--volume", vol, "--variants", variants,
               "--threshold", threshold, "--views", args.views, "--paper", paper, "--figures", figures,
               "--markdown", stem + ".md", "--csv", stem + ".csv", "--json", stem + ".json"]
        print("$", " ".join(cmd), flush=True)
        if subprocess.run(cmd).returncode != 0:
            return 1
    return plot_error_vs_time(args.out)


def plot_error_vs_time(out):
    """Image error (RMSE against the ray caster, 8-bit) against simulated
    frame time, every variant, both volumes: results/error_vs_time.png."""
    import json
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("(matplotlib is not available to %s: no error-vs-time plot)" % sys.executable)
        return 0
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, marker in (("table_4_1", "o"), ("table_4_2", "s")):
        t = json.load(open(os.path.join(out, name + ".json")))
        xs = [r["total_s"] for r in t["rows"]]
        ys = [r["rmse_vs_raycaster"] for r in t["rows"]]
        ax.scatter(xs, ys, marker=marker, label=t["volume"])
        for r in t["rows"]:
            ax.annotate(r["variant"], (r["total_s"], r["rmse_vs_raycaster"]), textcoords="offset points",
                        xytext=(4, 3), fontsize=8)
    ax.set_xlabel("simulated frame time (s)")
    ax.set_ylabel("RMSE against the ray caster (8-bit)")
    ax.set_title("Image error against run time, 4096-PE MP-2")
    ax.legend()
    fig.tight_layout()
    path = os.path.join(out, "error_vs_time.png")
    fig.savefig(path, dpi=120)
    print("wrote", path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
