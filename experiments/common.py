"""Helpers shared by the experiment scripts: where things are, and running
pwsim with a JSON report. Standard library only (any python3 runs them)."""
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PWSIM = os.environ.get("PWSIM", os.path.join(ROOT, "build", "cli", "pwsim"))


def platform(name):
    return os.path.join(ROOT, "platforms", name + ".xml")


def render(args):
    """Runs `pwsim render ARGS --report tmp` and returns (report, stdout)."""
    with tempfile.TemporaryDirectory() as tmp:
        rep = os.path.join(tmp, "report.json")
        cmd = [PWSIM, "render"] + args + ["--report", rep]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            sys.stderr.write("$ " + " ".join(cmd) + "\n" + proc.stderr)
            raise SystemExit(proc.returncode)
        with open(rep) as f:
            return json.load(f), proc.stdout
