#!/usr/bin/python3
"""One render run of the workflow: writes the report JSON to OUT, or, when
the configuration does not fit (exit status 2), {"error": message}, so that
a sweep can list it. The file appears only when complete (atomic rename).

Usage: experiments/one_run.py MACHINE VOLUME VARIANT OUT [--view RX,RY,RZ]
"""
import json
import os
import subprocess
import sys

from common import PWSIM, platform


def main():
    if len(sys.argv) < 5:
        print(__doc__)
        return 2
    machine, vol, variant, out = sys.argv[1:5]
    view = sys.argv[6] if len(sys.argv) > 6 and sys.argv[5] == "--view" else "30,20,0"
    tmp = out + ".tmp"
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    p = subprocess.run([PWSIM, "render", "--platform", platform(machine), "--volume", vol, "--variant", variant,
                        "--view", view, "--no-reference", "--report", tmp], capture_output=True, text=True)
    if p.returncode == 2:
        with open(tmp, "w") as f:
            json.dump({"error": p.stderr.strip()}, f)
    elif p.returncode != 0:
        sys.stderr.write(p.stderr)
        return p.returncode
    os.replace(tmp, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
