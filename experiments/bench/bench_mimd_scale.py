#!/usr/bin/python3
"""Benchmark: how far the one-actor-per-PE MIMD runs go, and the fast fidelity against the reference.

Each point is a whole `pwsim render` process under /usr/bin/time -v (wall,
peak memory, the simulated frame, messages): the strong-scaling study's
frame (box256, variant 5, view 30,20,0, --no-reference) by default, on the
T3D-like torus, the CS-2-like fat tree and the dragonfly, from 1024 PEs up,
doubling. A series stops at the first point that fails, is refused, or
takes more than --max-wall seconds (that point is kept: it says where and
why the series stops).

  torus      t3d-256 with --set torus_dims=X,Y,Z (2 PEs a node)
  fat-tree   cs2-256 with --set fat_tree_parameters=L;4,...;1,4,...;1,... (4-way switches)
  dragonfly  dragonfly-256 with --set dragonfly_parameters=G,1;C,1;R,1;N

--fidelity fast|reference|both (default fast). With both, each point runs
both fidelities and the row adds the fast one's relative difference from
the reference on every frame and set-up time (rotation, compositing,
total, pre-processing, load balancing) and whether every count is equal
(messages, bytes, sample records, nodes, nodes moved, steals). --repeats N
runs each point N times and keeps the median wall and peak (the machine is
shared and noisy). --volumes A,B runs each volume in turn.

--lock FILE runs each point of at least --lock-from PEs (default 16384)
under `flock FILE` (so that big runs of several users never overlap); its
wall time is /usr/bin/time's, without the wait for the lock.

--fit prints the host time's growth exponent in the PEs (a least-squares
fit of log wall against log PEs over each series' ran points).
--markdown FILE writes the rows as a Markdown page with the command and
the commit it ran at (docs/mimd-fidelity.md is one).

Writes OUT/bench_mimd_scale.json and prints one row per point. Run it on
purpose (minutes to tens of minutes; 8192 PEs and up several GB: on a
shared machine, one such run at a time), not in a test.

Usage: experiments/bench/bench_mimd_scale.py [--out DIR] [--machines torus,fat-tree,dragonfly] [--from PES] [--to PES] [--sizes P,P]
                                       [--variant V] [--volumes NAMES] [--fidelity F] [--repeats N]
                                       [--max-wall S] [--fit] [--markdown FILE] [--lock FILE [--lock-from PES]]
"""
import json
import math
import os
import statistics
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "lib"))
import groups  # noqa: F401,E402  (experiments/lib/groups.py: every group importable)
import perf_page
import settings
from pwsim_run import ROOT, find_pwsim, guard, parse_with_out, write_atomically, UsageError

GEN = os.path.join(ROOT, "platforms", "gen_platforms.py")
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable


def fat_tree(levels):
    """A fat tree of 4-way switches with 4^levels leaves, as cs2-256's."""
    return "%d;%s;1,%s;%s" % (levels, ",".join(["4"] * levels), ",".join(["4"] * (levels - 1)),
                              ",".join(["1"] * levels))


# PEs -> the shape; the torus has 2 PEs a node, a dragonfly's groups stay at
# most its routers per chassis (pwsim refuses more: SimGrid 3.32 crashes).
SHAPES = {
    "torus": ("t3d-256", "torus_dims", {16: "2,2,2", 64: "4,4,2", 256: "4,8,4", 1024: "8,8,8", 2048: "8,16,8",
                                        4096: "16,16,8", 8192: "16,16,16", 16384: "16,32,16", 32768: "32,32,16",
                                        65536: "32,32,32"}),
    "fat-tree": ("cs2-256", "fat_tree_parameters", {4 ** k: fat_tree(k) for k in range(2, 9)}),
    "dragonfly": ("dragonfly-256", "dragonfly_parameters", {
        16: "2,1;2,1;2,1;2", 64: "2,1;2,1;4,1;4", 256: "4,1;4,1;4,1;4", 1024: "4,1;4,1;8,1;8",
        2048: "8,1;4,1;8,1;8", 4096: "8,1;8,1;8,1;8", 8192: "8,1;8,1;8,1;16", 16384: "16,1;8,1;16,1;8",
        32768: "16,1;8,1;16,1;16", 65536: "16,1;16,1;16,1;16"}),
}
TIMES = ("rotation", "compositing", "total", "preprocessing", "load_balancing")


def elapsed_s(text):
    """/usr/bin/time -v's "h:mm:ss" or "m:ss.ss" in seconds."""
    s = 0.0
    for part in text.strip().split(":"):
        s = 60 * s + float(part)
    return s


def timed(args, lock=None):
    """ARGS under /usr/bin/time -v (under `flock LOCK` if given): (wall s,
    peak MB, exit status, last stderr line, user + system CPU s)."""
    t0 = time.monotonic()
    p = subprocess.run((["flock", lock] if lock else []) + ["/usr/bin/time", "-v"] + args, capture_output=True, text=True)
    wall = time.monotonic() - t0
    lines = p.stderr.splitlines()
    clock = [l.split("):", 1)[1] for l in lines if "Elapsed (wall clock)" in l]
    if clock:
        wall = elapsed_s(clock[0])  # the run's own, without waiting for the lock
    peak = next((int(l.split(":")[1]) / 1024 for l in lines if "Maximum resident set size" in l), 0.0)
    cpu = sum(float(l.split(":")[1]) for l in lines if "User time (seconds)" in l or "System time (seconds)" in l)
    said = [l for l in lines if l.strip() and not l.startswith("\t") and not l.startswith("Command")]
    return wall, peak, p.returncode, said[-1] if said else "", cpu


def counts(r):
    """The counts both fidelities must give alike."""
    lb = r.get("load_balancing", {})
    return {"messages": r["network"]["messages"], "bytes": r["network"]["bytes"],
            "sample_records": r["network"].get("sample_records"), "nodes": r["nodes"]["total"],
            "max_nodes_per_pe": r["nodes"]["max_per_pe"], "nodes_moved": lb.get("nodes_moved"),
            "steals": lb.get("steals")}


def platform_file(a, machine, pes):
    base, prop, shapes = SHAPES[machine]
    xml = os.path.join(a.out, "machines", "%s-%d.xml" % (machine, pes))
    os.makedirs(os.path.dirname(xml), exist_ok=True)
    if os.path.exists(xml):
        return xml, None
    gen = subprocess.run([PY, GEN, "machine", "--base", base, "--set", "%s=%s" % (prop, shapes[pes]), "--out", xml],
                         capture_output=True, text=True)
    return xml, None if gen.returncode == 0 else gen.stderr.strip().splitlines()[-1]


def run_one(a, xml, machine, pes, volume, fidelity):
    """One fidelity's point: its median wall and peak over --repeats, its report."""
    report = os.path.join(a.out, "reports", "%s-%d-%s-v%s-%s.json" % (machine, pes, volume, a.variant, fidelity))
    os.makedirs(os.path.dirname(report), exist_ok=True)
    walls, peaks, cpus = [], [], []
    for _ in range(a.repeats):
        wall, peak, status, err, cpu = timed([find_pwsim(), "render", "--platform", xml, "--volume", volume, "--variant",
                                         a.variant, "--view", "30,20,0", "--no-reference", "--fidelity", fidelity,
                                         "--report", report], a.lock if pes >= a.lock_from else None)
        if status != 0:
            return {"status": "refused" if status == 2 else "failed", "reason": err or "exit status %d" % status,
                    "wall_s": wall, "peak_mb": peak}
        walls.append(wall)
        peaks.append(peak)
        cpus.append(cpu)
        if wall > a.max_wall:
            break
    r = json.load(open(report))
    return {"status": "ran", "wall_s": statistics.median(walls), "peak_mb": statistics.median(peaks),
            "cpu_s": statistics.median(cpus), "walls_s": walls, "times_s": {k: r["time_s"][k] for k in TIMES}, "counts": counts(r),
            "estimate_mb": r["host_memory_estimate_bytes"] / 1e6, "fidelity_report": r.get("fidelity")}


def point(a, machine, pes, volume):
    row = {"machine": machine, "pes": pes, "shape": SHAPES[machine][2][pes], "variant": a.variant, "volume": volume}
    xml, refused = platform_file(a, machine, pes)
    if refused:
        return dict(row, status="refused", reason=refused)
    fids = ("reference", "fast") if a.fidelity == "both" else (a.fidelity,)
    runs = {f: run_one(a, xml, machine, pes, volume, f) for f in fids}
    row["runs"] = runs
    bad = next((r for r in runs.values() if r["status"] != "ran"), None)
    if bad:
        return dict(row, status=bad["status"], reason=bad["reason"], wall_s=bad["wall_s"], peak_mb=bad["peak_mb"])
    main = runs[fids[-1]]
    row.update(status="ran", wall_s=main["wall_s"], peak_mb=main["peak_mb"], cpu_s=main["cpu_s"], simulated_s=main["times_s"]["total"],
               messages=main["counts"]["messages"])
    if a.fidelity == "both":
        ref, fast = runs["reference"], runs["fast"]
        row["rel_diff"] = {k: (abs(fast["times_s"][k] - ref["times_s"][k]) / ref["times_s"][k]
                               if ref["times_s"][k] else abs(fast["times_s"][k])) for k in TIMES}
        row["worst_rel_diff"] = max(row["rel_diff"].values())
        row["counts_equal"] = ref["counts"] == fast["counts"]
        row["speedup"] = ref["wall_s"] / fast["wall_s"] if fast["wall_s"] else None
    return row


def exponent(rows):
    """Least-squares slope of log wall against log PEs; None under two points."""
    pts = [(math.log(r["pes"]), math.log(r["wall_s"])) for r in rows if r["status"] == "ran" and r["wall_s"] > 0]
    if len(pts) < 2:
        return None
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sxx if sxx else None


def line(row):
    head = "%-9s %6d PEs %-8s %-20s" % (row["machine"], row["pes"], row["volume"], row["shape"])
    if row["status"] != "ran":
        return "%s %s: %s" % (head, row["status"], row["reason"])
    text = "%s %8.1f s (CPU %.1f s) %8.0f MB  simulated %.6g s, %d messages" % (
        head, row["wall_s"], row["cpu_s"], row["peak_mb"], row["simulated_s"], row["messages"])
    if "rel_diff" in row:
        text += "; reference %.1f s (CPU %.1f s), worst rel diff %.2e, counts %s" % (
            row["runs"]["reference"]["wall_s"], row["runs"]["reference"]["cpu_s"], row["worst_rel_diff"], "equal" if row["counts_equal"] else "DIFFER")
    return text


def commit():
    p = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return p.stdout.strip() or "unknown"


def markdown(a, rows, fits):
    out = ["# MIMD fidelities: the fast one against the reference, and how far each goes", "",
           "Generated by `experiments/bench/bench_mimd_scale.py %s` at commit %s on this project's machine (2 cores, "
           "24 GB, shared: wall times are medians of %d run(s) and vary by tens of percent). Do not edit by hand."
           % (" ".join(sys.argv[1:]), commit(), a.repeats), "",
           "Each row is one `pwsim render` process a fidelity (variant %s, view 30,20,0, --no-reference). "
           "rel diff: the fast fidelity's largest relative difference from the reference over the frame's "
           "rotation, compositing and total and the set-up's pre-processing and load balancing; counts: messages, "
           "bytes, sample records, nodes, nodes per PE, nodes moved, steals, all equal or not." % a.variant, ""]
    both = a.fidelity == "both"
    if both:
        out += ["| machine | PEs | volume | reference wall (CPU) s | fast wall (CPU) s | fast peak MB | "
                "simulated total s | rel diff total | rel diff set-up (pre, lb) | worst rel diff | counts |",
                "|---|---|---|---|---|---|---|---|---|---|---|"]
    else:
        out += ["| machine | PEs | volume | fidelity | wall s | CPU s | peak MB | simulated total s | messages |",
                "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["status"] != "ran":
            out.append("| %s | %d | %s | %s: %s |" % (r["machine"], r["pes"], r["volume"], r["status"], r["reason"]))
        elif both:
            d = r["rel_diff"]
            out.append("| %s | %d | %s | %.1f (%.1f) | %.1f (%.1f) | %.0f | %.6g | %.2e | %.2e, %.2e | %.2e | %s |" % (
                r["machine"], r["pes"], r["volume"], r["runs"]["reference"]["wall_s"],
                r["runs"]["reference"]["cpu_s"], r["runs"]["fast"]["wall_s"], r["runs"]["fast"]["cpu_s"],
                r["runs"]["fast"]["peak_mb"], r["simulated_s"], d["total"], d["preprocessing"], d["load_balancing"],
                r["worst_rel_diff"], "equal" if r["counts_equal"] else "differ"))
        else:
            out.append("| %s | %d | %s | %s | %.1f | %.1f | %.0f | %.6g | %d |" % (
                r["machine"], r["pes"], r["volume"], a.fidelity, r["wall_s"], r["cpu_s"], r["peak_mb"], r["simulated_s"],
                r["messages"]))
    if fits:
        out += ["", "Host time's growth exponent in the PEs (least squares of log wall on log PEs):", ""]
        out += ["- %s, %s: %s" % (m, v, "%.2f" % e if e is not None else "fewer than two points")
                for (m, v), e in fits.items()]
    return "\n".join(out) + "\n"


def main():
    def more(ap):
        ap.add_argument("--machines", default="torus,dragonfly")
        ap.add_argument("--sizes", help="PE counts, comma-separated (instead of --from/--to)")
        ap.add_argument("--from", dest="lo", type=int, default=1024)
        ap.add_argument("--to", dest="hi", type=int, default=32768)
        ap.add_argument("--variant", help="default: settings.MIMD_SCALE_VARIANT (5)")
        ap.add_argument("--volumes", "--volume", dest="volumes", default="box256")
        ap.add_argument("--fidelity", default="fast", choices=["fast", "reference", "both"])
        ap.add_argument("--repeats", type=int, default=1)
        ap.add_argument("--max-wall", type=float, default=600.0)
        ap.add_argument("--fit", action="store_true")
        ap.add_argument("--markdown")
        ap.add_argument("--lock", help="run the points of at least --lock-from PEs under `flock LOCK`")
        ap.add_argument("--lock-from", type=int, default=16384)
    a = parse_with_out(__doc__, more)
    a.variant = a.variant or settings.MIMD_SCALE_VARIANT
    if a.repeats < 1:
        raise UsageError("--repeats: at least 1")
    try:
        sizes = {int(x) for x in a.sizes.split(",")} if a.sizes else set()
    except ValueError:
        raise UsageError("--sizes: PE counts, comma-separated (got '%s')" % a.sizes)
    pes_in = sizes.__contains__

    def write(done, fits):
        write_atomically(os.path.join(a.out, "bench_mimd_scale.json"), json.dumps(done, indent=1) + "\n")
        if a.markdown:
            write_atomically(a.markdown, markdown(a, done, fits))
    rows, fits = [], {}
    for machine in a.machines.split(","):
        if machine not in SHAPES:
            raise UsageError("--machines: unknown machine '%s' (known: %s)" % (machine, ", ".join(SHAPES)))
        for volume in a.volumes.split(","):
            series = []
            for pes in sorted(p for p in SHAPES[machine][2] if (pes_in(p) if a.sizes else a.lo <= p <= a.hi)):
                row = point(a, machine, pes, volume)
                series.append(row)
                print(line(row), flush=True)
                write(rows + series, fits)  # as it goes: a stopped run keeps its rows
                if row["status"] != "ran" or row["wall_s"] > a.max_wall:
                    break
            rows += series
            if a.fit:
                fits[(machine, volume)] = exponent(series)
                print("%-9s %-8s host time's exponent in the PEs: %s" % (
                    machine, volume, "%.2f" % fits[(machine, volume)] if fits[(machine, volume)] is not None
                    else "fewer than two points"), flush=True)
    write(rows, fits)
    return 0


def title(argv):
    """The page's section: one for the default variant, one for each other."""
    variant = next((v.split("=", 1)[1] if "=" in v else (argv[i + 1] if i + 1 < len(argv) else "")
                    for i, v in enumerate(argv) if v == "--variant" or v.startswith("--variant=")), None)
    base = "How far the one-actor-per-PE MIMD runs go"
    return base if variant in (None, settings.MIMD_SCALE_VARIANT) else "%s: variant %s" % (base, variant)


if __name__ == "__main__":
    sys.exit(perf_page.run(main, title(sys.argv[1:])))
