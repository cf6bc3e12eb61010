#!/usr/bin/python3
"""Interrupted work resumes (issue 15, item 8): experiments/run_all.py
--quick is killed midway, once with SIGKILL (what the out-of-memory killer
or a lost machine does: Snakemake's lock stays behind) and once with
SIGINT; each time the main command run again must finish, say that it
released the stale lock (SIGKILL), and give the same results as an
uninterrupted run: the tables, predictions and the speed-up experiment,
wall-clock fields left out. About three quick main jobs of time: ctest
label `workflow`, outside the quick suite.

Usage: tests/check_resume.py PWSIM_BINARY [--kill-after SECONDS]
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUN_ALL = os.path.join(ROOT, "experiments", "run_all.py")
COMPARED = ["table_4_1.json", "table_4_2.json", "predictions.json", "resampling_speedup.json"]


def without_wall(x):
    if isinstance(x, dict):
        return {k: without_wall(v) for k, v in x.items() if "wall" not in k and "samples_per_s" not in k}
    if isinstance(x, list):
        return [without_wall(v) for v in x]
    return x


def run(cwd, out, env, kill=None, after=30.0):
    """run_all.py --quick in `cwd` into `out`; with `kill`, that signal to
    its whole process group after `after` seconds. Returns (status, stderr)."""
    p = subprocess.Popen([sys.executable, RUN_ALL, "--quick", "--out", out], cwd=cwd, env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    if kill is None:
        _, err = p.communicate()
        return p.returncode, err
    time.sleep(after)
    if p.poll() is None:
        os.killpg(p.pid, kill)
    _, err = p.communicate()
    if kill == signal.SIGKILL:
        time.sleep(1) # children die with the group
    return p.returncode, err


def results(out):
    return {f: without_wall(json.load(open(os.path.join(out, f)))) for f in COMPARED}


def main():
    env = dict(os.environ, PWSIM=os.path.abspath(sys.argv[1])) # the runs start in other folders
    after = float(sys.argv[sys.argv.index("--kill-after") + 1]) if "--kill-after" in sys.argv else 30.0
    bad = []
    with tempfile.TemporaryDirectory() as tmp:
        ref_cwd, ref_out = os.path.join(tmp, "ref"), os.path.join(tmp, "ref-out")
        os.makedirs(ref_cwd)
        status, err = run(ref_cwd, ref_out, env)
        if status != 0:
            print("uninterrupted run failed:\n" + err[-2000:])
            return 1
        ref = results(ref_out)
        for sig in (signal.SIGKILL, signal.SIGINT):
            cwd, out = os.path.join(tmp, sig.name), os.path.join(tmp, sig.name + "-out")
            os.makedirs(cwd)
            run(cwd, out, env, kill=sig, after=after)
            t0 = time.monotonic()
            status, err = run(cwd, out, env)
            print("%s at %.0f s, then a rerun: exit %d in %.0f s" % (sig.name, after, status, time.monotonic() - t0))
            if status != 0:
                bad.append("%s: the rerun failed: %s" % (sig.name, err[-1500:]))
                continue
            if sig == signal.SIGKILL and "released a stale lock" not in err:
                bad.append("SIGKILL: the rerun did not say it released the stale lock")
            got = results(out)
            for f in COMPARED:
                if got[f] != ref[f]:
                    bad.append("%s: %s differs from the uninterrupted run's" % (sig.name, f))
    for b in bad:
        print(b)
    print("%d problems" % len(bad))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
