#!/usr/bin/python3
"""platforms/gen_platforms.py and its `machine` command, end to end:

* every shipped platform is what the generator writes, both ways
  (regenerating all, and `machine --base NAME` with no change), byte for byte;
* the property names the files write are those `pwsim platform --list-params
  --json` lists, and the text listing has the same rows; a name pwsim does
  not read (a pwsim that lists fewer) stops the generator with exit 2;
* a 256-PE MP-2 with a doubled router channel width loads, says "set by the
  user", and netbench's conflict-free router row follows the closed form
  16 passes x (router_setup_cycles + 32 / width) cycles at 80 ns;
* `pwsim netbench --machine router_channel_bits_per_cycle=2` (and the X-net
  width) follows the same closed form on the shipped 4096-PE file;
* the dragonfly: netbench's pairs row on dragonfly-16 is the start-up, two
  link latencies and the bytes over one link;
* bad input (a base, a property, a value): exit 2, one line, the nearest name.

Usage: tests/check_machines.py PWSIM_BINARY   (about 5 s)
"""
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GEN = [sys.executable, os.path.join(ROOT, "platforms", "gen_platforms.py")]
PLATFORMS = os.path.join(ROOT, "platforms")


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True)


def shipped():
    return sorted(f[:-4] for f in os.listdir(PLATFORMS) if f.endswith(".xml"))


def same_bytes(a, b):
    with open(a, "rb") as fa, open(b, "rb") as fb:
        return fa.read() == fb.read()


def check_regeneration(pwsim, tmp, bad):
    out = os.path.join(tmp, "all")
    os.mkdir(out)
    r = run(GEN + ["--out", out, "--pwsim", pwsim])
    if r.returncode != 0:
        bad.append("regenerating failed: " + r.stderr)
        return
    if sorted(f[:-4] for f in os.listdir(out)) != shipped():
        bad.append("regenerated %s, shipped %s" % (sorted(os.listdir(out)), shipped()))
    for name in shipped():
        if not same_bytes(os.path.join(out, name + ".xml"), os.path.join(PLATFORMS, name + ".xml")):
            bad.append("platforms/%s.xml is not what gen_platforms.py writes" % name)
        one = os.path.join(tmp, name + ".xml")
        r = run(GEN + ["machine", "--base", name, "--out", one, "--pwsim", pwsim])
        if r.returncode != 0 or not same_bytes(one, os.path.join(PLATFORMS, name + ".xml")):
            bad.append("machine --base %s (no change) is not the shipped file: %s" % (name, r.stderr))


def check_names(pwsim, tmp, bad):
    listed = json.loads(run([pwsim, "platform", "--list-params", "--json"]).stdout)["properties"]
    names = {}
    for p in listed:
        names.setdefault(p["family"], []).append(p["name"])
        if set(p) != {"name", "family", "kind", "unit", "meaning", "required"}:
            bad.append("list-params --json entry %s" % p)
    text = run([pwsim, "platform", "--list-params"]).stdout.splitlines()
    rows = [ln.split()[0] for ln in text if ln and not ln.startswith("#") and not ln.startswith("property")]
    if rows != names["simd"] + names["mimd"]:
        bad.append("the text listing's rows differ from the JSON's")
    if "dragonfly_parameters" not in names["mimd"] or "router_channel_bits_per_cycle" not in names["simd"]:
        bad.append("list-params lacks the new properties")
    # A pwsim that does not read router_setup_cycles: the generator refuses to write it.
    fake = os.path.join(tmp, "fake-pwsim")
    less = [p for p in listed if p["name"] != "router_setup_cycles"]
    with open(fake, "w") as f:
        f.write("#!/bin/sh\ncat <<'EOF'\n%s\nEOF\n" % json.dumps({"properties": less}))
    os.chmod(fake, 0o755)
    r = run(GEN + ["machine", "--base", "mp2-4096", "--out", os.path.join(tmp, "x.xml"), "--pwsim", fake])
    if r.returncode != 2 or "router_setup_cycles" not in r.stderr or os.path.exists(os.path.join(tmp, "x.xml")):
        bad.append("an unread property name was not refused: rc %d, %r" % (r.returncode, r.stderr))


def netbench(pwsim, platform, tmp, extra=()):
    path = os.path.join(tmp, "nb.json")
    r = run([pwsim, "netbench", "--platform", platform, "--json", path] + list(extra))
    if r.returncode != 0:
        raise SystemExit("netbench %s: %s" % (platform, r.stderr))
    return {row["pattern"]: row for row in json.load(open(path))}


def close(a, b, rel=1e-9):
    # 1e-9 relative: SimGrid merges events within 1 ns (surf/precision) and
    # rounds dates; the closed forms are exact otherwise.
    return abs(a - b) <= rel * abs(b)


def check_router_width(pwsim, tmp, bad):
    rows = {}
    for width in (1, 2):
        path = os.path.join(tmp, "mp2-256-w%d.xml" % width)
        r = run(GEN + ["machine", "--base", "mp2-4096", "--pe-rows", "16", "--pe-cols", "16", "--set",
                       "router_channel_bits_per_cycle=%d" % width, "--out", path, "--pwsim", pwsim])
        if r.returncode != 0:
            bad.append("machine mp2-256 width %d: %s" % (width, r.stderr))
            return
        text = open(path).read()
        if "set by the user; mp2-4096 has 1, derived" not in text or 'radical="0-255"' not in text:
            bad.append("mp2-256 width %d: no 'set by the user' or not 256 PEs" % width)
        rows[width] = netbench(pwsim, path, tmp)["conflict-free"]
        # 4 bytes a PE: 16 passes (one per PE of a cluster) of set-up + 32 bit-times.
        want = 16 * (7 + 32 / width) * 80e-9
        if rows[width]["passes"] != 16 or not close(rows[width]["simulated_s"], want):
            bad.append("conflict-free at width %d: %s s, %s passes; closed form %s s" % (
                width, rows[width]["simulated_s"], rows[width]["passes"], want))


def check_machine_option(pwsim, tmp, bad):
    """pwsim's --machine on a width carries it to the cluster's bw, as the generator does."""
    mp2 = os.path.join(PLATFORMS, "mp2-4096.xml")
    for name, pattern, width, want in (("router_channel_bits_per_cycle", "conflict-free", 2, 16 * (7 + 16) * 80e-9),
                                       ("xnet_link_bits_per_cycle", "shift-1-E", 4, (3 + 32 / 4) * 80e-9)):
        row = netbench(pwsim, mp2, tmp, ["--machine", "%s=%d" % (name, width)])[pattern]
        if not close(row["simulated_s"], want):
            bad.append("--machine %s=%d: %s %s s, closed form %s s" % (name, width, pattern, row["simulated_s"], want))


def check_dragonfly(pwsim, tmp, bad):
    B = 65536
    rows = netbench(pwsim, os.path.join(PLATFORMS, "dragonfly-16.xml"), tmp, ["--bytes", str(B)])
    # pairs: nodes 2k and 2k+1 share a router: up to it and down again.
    want = 2450 / 2.45e9 + 2 * 858 / 2.45e9 + B / 25e9
    if rows["pairs"]["network"] != "dragonfly" or not close(rows["pairs"]["simulated_s"], want):
        bad.append("dragonfly-16 pairs: %s s on %s; closed form %s s" % (
            rows["pairs"]["simulated_s"], rows["pairs"]["network"], want))
    # all-to-one: node 0's one link carries the 15 others' bytes.
    if rows["all-to-one"]["simulated_s"] < 15 * B / 25e9:
        bad.append("dragonfly-16 all-to-one beats its link: %s s" % rows["all-to-one"]["simulated_s"])


def check_bad_input(pwsim, tmp, bad):
    out = os.path.join(tmp, "bad.xml")
    cases = [(["--base", "mp2-4069"], "nearest known: mp2-4096"),
             (["--base", "mp2-4096", "--set", "router_chanel_bits_per_cycle=2"],
              "nearest known: router_channel_bits_per_cycle"),
             (["--base", "mp2-4096", "--pe-rows", "48"], "power of two"),
             (["--base", "mp2-4096", "--set", "clock_hz=fast"], "clock_hz=fast: not a number"),
             (["--base", "mp2-4096", "--set", "pe_count=5"], "not settable"),
             (["--base", "mp2-4096", "--set", "router_cluster_rows=3"], "does not divide"),
             (["--base", "cs2-256", "--set", "torus_dims=2,2,2"], "its shape is fat_tree_parameters"),
             (["--base", "dragonfly-256", "--set", "dragonfly_groups=8"], "routers per chassis")]
    for args, want in cases:
        if os.path.exists(out):
            os.remove(out)
        r = run(GEN + ["machine"] + args + ["--out", out, "--pwsim", pwsim])
        lines = r.stderr.strip().splitlines()
        if r.returncode != 2 or len(lines) != 1 or want not in lines[0] or os.path.exists(out):
            bad.append("machine %s: rc %d, %r (wanted exit 2 and '%s')" % (" ".join(args), r.returncode, r.stderr,
                                                                           want))


def main():
    pwsim = sys.argv[1]
    bad = []
    with tempfile.TemporaryDirectory() as tmp:
        for check in (check_regeneration, check_names, check_router_width, check_machine_option, check_dragonfly,
                      check_bad_input):
            check(pwsim, tmp, bad)
    for b in bad:
        print("FAIL:", b)
    print("check_machines: %s" % ("%d failures" % len(bad) if bad else "all passed"))
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
