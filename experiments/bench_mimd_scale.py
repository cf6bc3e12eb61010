#!/usr/bin/python3
"""Benchmark: how far the one-actor-per-PE MIMD runs go on this machine.

The strong-scaling study's frame (box256, variant 5, view 30,20,0,
--no-reference) on the T3D-like torus and the dragonfly, from 1024 PEs
up, doubling, each a whole `pwsim render` process under /usr/bin/time:
wall, peak memory, the simulated frame, messages. A machine's series stops
at the first point that fails, is refused, or takes more than --max-wall
seconds (that point is kept: it says where and why the series stops).

  torus      t3d-256 with --set torus_dims=X,Y,Z (2 PEs a node)
  dragonfly  dragonfly-256 with --set dragonfly_parameters=G,1;C,1;R,1;N

Writes OUT/bench_mimd_scale.json and prints one row per point. Run it on
purpose (minutes to tens of minutes; 8192 PEs and up several GB: on a
shared machine, one such run at a time), not in a test.

Usage: experiments/bench_mimd_scale.py [--out DIR] [--machines torus,dragonfly] [--from PES] [--to PES]
                                       [--variant V] [--volume NAME] [--max-wall S]
"""
import json
import os
import subprocess
import sys
import time

from pwsim_run import ROOT, find_pwsim, guard, parse_with_out, write_atomically, UsageError

GEN = os.path.join(ROOT, "platforms", "gen_platforms.py")
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
# PEs -> the shape; the torus has 2 PEs a node, a dragonfly's groups stay at
# most its routers per chassis (pwsim refuses more: SimGrid 3.32 crashes).
SHAPES = {
    "torus": ("t3d-256", "torus_dims", {1024: "8,8,8", 2048: "8,16,8", 4096: "16,16,8", 8192: "16,16,16",
                                        16384: "16,32,16", 32768: "32,32,16"}),
    "dragonfly": ("dragonfly-256", "dragonfly_parameters", {
        1024: "4,1;4,1;8,1;8", 2048: "8,1;4,1;8,1;8", 4096: "8,1;8,1;8,1;8", 8192: "8,1;8,1;8,1;16",
        16384: "16,1;8,1;16,1;8", 32768: "16,1;8,1;16,1;16"}),
}


def timed(args):
    """ARGS under /usr/bin/time -v: (wall s, peak MB, exit status, last stderr line)."""
    t0 = time.monotonic()
    p = subprocess.run(["/usr/bin/time", "-v"] + args, capture_output=True, text=True)
    wall = time.monotonic() - t0
    lines = p.stderr.splitlines()
    peak = next((int(l.split(":")[1]) / 1024 for l in lines if "Maximum resident set size" in l), 0.0)
    said = [l for l in lines if l.strip() and not l.startswith("\t") and not l.startswith("Command")]
    return wall, peak, p.returncode, said[-1] if said else ""


def point(a, machine, pes):
    base, prop, shapes = SHAPES[machine]
    xml = os.path.join(a.out, "machines", "%s-%d.xml" % (machine, pes))
    os.makedirs(os.path.dirname(xml), exist_ok=True)
    gen = subprocess.run([PY, GEN, "machine", "--base", base, "--set", "%s=%s" % (prop, shapes[pes]), "--out", xml],
                         capture_output=True, text=True)
    row = {"machine": machine, "pes": pes, "shape": shapes[pes], "variant": a.variant, "volume": a.volume}
    if gen.returncode != 0:
        return dict(row, status="refused", reason=gen.stderr.strip().splitlines()[-1])
    report = os.path.join(a.out, "reports", "%s-%d.json" % (machine, pes))
    os.makedirs(os.path.dirname(report), exist_ok=True)
    wall, peak, status, err = timed([find_pwsim(), "render", "--platform", xml, "--volume", a.volume, "--variant",
                                     a.variant, "--view", "30,20,0", "--no-reference", "--report", report])
    row.update(wall_s=wall, peak_mb=peak)
    if status != 0:
        return dict(row, status="refused" if status == 2 else "failed", reason=err or "exit status %d" % status)
    r = json.load(open(report))
    return dict(row, status="ran", simulated_s=r["time_s"]["total"], messages=r["network"]["messages"],
                estimate_mb=r["host_memory_estimate_bytes"] / 1e6, pwsim_wall_s=r.get("wall_s"))


def main():
    def more(ap):
        ap.add_argument("--machines", default="torus,dragonfly")
        ap.add_argument("--from", dest="lo", type=int, default=1024)
        ap.add_argument("--to", dest="hi", type=int, default=32768)
        ap.add_argument("--variant", default="5")
        ap.add_argument("--volume", default="box256")
        ap.add_argument("--max-wall", type=float, default=600.0)
    a = parse_with_out(__doc__, more)
    rows = []
    for machine in a.machines.split(","):
        if machine not in SHAPES:
            raise UsageError("--machines: unknown machine '%s' (known: %s)" % (machine, ", ".join(SHAPES)))
        for pes in sorted(p for p in SHAPES[machine][2] if a.lo <= p <= a.hi):
            row = point(a, machine, pes)
            rows.append(row)
            print("%-9s %6d PEs %-18s %s" % (machine, pes, row["shape"], (
                "%8.1f s %8.0f MB  simulated %.3g s, %d messages" % (
                    row["wall_s"], row["peak_mb"], row["simulated_s"], row["messages"]) if row["status"] == "ran"
                else "%s: %s" % (row["status"], row["reason"]))), flush=True)
            if row["status"] != "ran" or row["wall_s"] > a.max_wall:
                break
    write_atomically(os.path.join(a.out, "bench_mimd_scale.json"), json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(guard(main))
