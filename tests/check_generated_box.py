#!/usr/bin/python3
"""The what-if sweeps' generated box (experiments/pwsim_run.py: boxN for N
above the built-ins' 256, e.g. box512, written as a raw file):

- write_box(64) read back with its dims renders the same image, bit for
  bit (float digest), and the same simulated time as the built-in box64
  (variants 0 and 5 on the 4096-PE MP-2), so box512 is the built-in box's
  shape at 512;
- volume_args names box512 a raw file with dims [512,512,512] and leaves
  the built-ins (box256) alone;
- a box512 point that cannot fit 64 KB a PE (the 1024-PE MP-2) is refused
  by the sweep's pre-check before pwsim runs and before the 128 MB file is
  written (its time is printed, not asserted: timing belongs in benchmarks).

Usage: tests/check_generated_box.py PWSIM   (about 2 s)
"""
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "experiments"))


def frames(pwsim, vol_args):
    with tempfile.TemporaryDirectory() as tmp:
        rep = os.path.join(tmp, "r.json")
        subprocess.run([pwsim, "render", "--platform", os.path.join(ROOT, "platforms", "mp2-4096.xml")] + vol_args +
                       ["--variants", "0,5", "--no-reference", "--report", rep], check=True, capture_output=True)
        return [(f["image"]["float_digest"], f["time_s"]["total"]) for f in json.load(open(rep))["frames"]]


def main():
    pwsim = os.path.abspath(sys.argv[1])
    os.environ["PWSIM"] = pwsim
    import pwsim_run
    import whatif_point
    with tempfile.TemporaryDirectory() as tmp:
        raw = pwsim_run.write_box(os.path.join(tmp, "box64.raw"), 64)
        got = frames(pwsim, ["--volume", raw, "--set", "volume.dims=[64,64,64]", "--set", "volume.type=uint8"])
        want = frames(pwsim, ["--volume", "box64"])
        if got != want:
            print("FAIL: the written box64 gives %s, the built-in %s" % (got, want))
            return 1
        args = pwsim_run.volume_args("box512", os.path.join(tmp, "v"))
        if args[1] != os.path.join(tmp, "v", "box512.raw") or "volume.dims=[512,512,512]" not in args or \
                os.path.getsize(args[1]) != 512 ** 3 or pwsim_run.volume_args("box256", tmp) != ["--volume", "box256"]:
            print("FAIL: volume_args %s" % args)
            return 1
        point = {"base": "mp2-4096", "changes": [("pe_grid", "32x32")], "machine": "mp2-4096+pe_grid=32x32",
                 "variant": "5", "volume": "box512", "view": "30,20,0", "id": "p"}
        t0 = time.monotonic()
        rec = whatif_point.run_point({"render": []}, point, os.path.join(tmp, "out"))
        took = time.monotonic() - t0
        if rec["status"] != "refused" or "does not fit PE memory" not in rec["reason"] or \
                "refused before running pwsim" not in rec["reason"]:
            print("FAIL: box512 on 1024 PEs: %s in %.2f s: %s" % (rec["status"], took, rec.get("reason")))
            return 1
        print("box512 on 1024 PEs refused in %.2f s: %s" % (took, rec["reason"][:90]))
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
