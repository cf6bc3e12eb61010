#!/usr/bin/python3
"""One render run of the workflow: writes the report JSON to OUT, or, when
the configuration does not fit (exit status 2), {"error": message}, so that
a sweep can list it. The file appears only when complete (atomic rename).

Usage: experiments/one_run.py MACHINE VOLUME VARIANT OUT [--view RX,RY,RZ]
"""
import json
import os
import sys

import settings
from pwsim_run import PwsimError, UsageError, guard, platform, run


def main():
    if len(sys.argv) < 5:
        raise UsageError("usage: one_run.py MACHINE VOLUME VARIANT OUT [--view RX,RY,RZ]")
    machine, vol, variant, out = sys.argv[1:5]
    view = sys.argv[6] if len(sys.argv) > 6 and sys.argv[5] == "--view" else settings.VIEW
    tmp = out + ".tmp"
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    try:
        run(["render", "--platform", platform(machine), "--volume", vol, "--variant", variant, "--view", view,
             "--no-reference", "--report", tmp])
    except PwsimError as e:
        if e.status != 2:
            raise
        with open(tmp, "w") as f:
            json.dump({"error": e.stderr.strip()}, f)
    os.replace(tmp, out)
    return 0


if __name__ == "__main__":
    sys.exit(guard(main))
