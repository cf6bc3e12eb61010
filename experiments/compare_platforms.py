#!/usr/bin/python3
"""Compare platforms: the same scene and variant on several platform files.

Prints, side by side, the machine parameters that differ between the files
(a diff of the machine, not of the text: every <prop> of the top zone and
the speed, bandwidth, latency and size of each <cluster>), then the results
of one frame on each: time by phase, router messages and collisions,
congestion, and the speed-up against the first file.

Usage: experiments/compare_platforms.py A.xml B.xml [...] [--volume box64] [--variant 0]
                                        [--view 30,20,0] [--scene FILE]
Example: experiments/compare_platforms.py platforms/mp1-4096.xml platforms/mp2-4096.xml
"""
import argparse
import os
import sys
import xml.etree.ElementTree as ET

from common import render


def machine(path):
    """The parameters of a platform file, as name -> text."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise SystemExit("compare: %s: %s" % (path, e))
    zone = root.find("zone")
    if zone is None:
        raise SystemExit("compare: %s: no top <zone>" % path)
    p = {"zone id": zone.get("id")}
    for prop in zone.findall("prop"):
        p[prop.get("id")] = prop.get("value")
    for c in zone.findall("cluster"):
        cid = c.get("id")
        first, last = c.get("radical", "0-0").split("-")
        p["%s hosts" % cid] = str(int(last) - int(first) + 1)
        for a in ("speed", "bw", "lat", "sharing_policy"):
            if c.get(a) is not None:
                p["%s %s" % (cid, a)] = c.get(a)
    for cfg in root.findall("config"):
        for prop in cfg.findall("prop"):
            p["config " + prop.get("id")] = prop.get("value")
    return p


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("platforms", nargs="+")
    ap.add_argument("--volume", default="box64")
    ap.add_argument("--variant", default="0")
    ap.add_argument("--view", default="30,20,0")
    ap.add_argument("--scene")
    args = ap.parse_args()
    if len(args.platforms) < 2:
        ap.error("give at least two platform files")
    names = [os.path.basename(p) for p in args.platforms]
    params = [machine(p) for p in args.platforms]
    keys = sorted(set().union(*params))
    w = max(max(len(n) for n in names), 20) + 2
    print("# machine parameters that differ")
    print("%-34s" % "parameter" + "".join("%*s" % (w, n) for n in names))
    for k in keys:
        vals = [p.get(k, "-") for p in params]
        if len(set(vals)) > 1:
            print("%-34s" % k[:34] + "".join("%*s" % (w, v[:w - 2]) for v in vals))
    print("\n# one frame: %s, variant %s, view %s" % (args.scene or args.volume, args.variant, args.view))
    rows = []
    for p in args.platforms:
        cmd = ["--platform", p, "--variant", args.variant, "--view", args.view, "--no-reference"]
        cmd += ["--scene", args.scene] if args.scene else ["--volume", args.volume]
        rep, _ = render(cmd)
        rows.append(rep)
    metrics = [("PEs", lambda r: r["platform"]["pes"], "%d"),
               ("rotation_s", lambda r: r["time_s"]["rotation"], "%.6f"),
               ("compositing_s", lambda r: r["time_s"]["compositing"], "%.6f"),
               ("total_s", lambda r: r["time_s"]["total"], "%.6f"),
               ("preprocessing_s", lambda r: r["time_s"]["preprocessing"], "%.6f"),
               ("router messages", lambda r: r["router"]["messages"], "%d"),
               ("router collisions", lambda r: r["router"]["collisions"], "%d"),
               ("congestion", lambda r: r["router"]["congestion"], "%.3f"),
               ("x-net messages", lambda r: r["xnet"]["messages"], "%d"),
               ("speed-up vs first", lambda r: rows[0]["time_s"]["total"] / r["time_s"]["total"], "%.3f")]
    print("%-34s" % "result" + "".join("%*s" % (w, n) for n in names))
    for name, f, fmt in metrics:
        print("%-34s" % name + "".join("%*s" % (w, fmt % f(r)) for r in rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
