#!/usr/bin/python3
"""One-line mutations of the code that decides published numbers, one at a time.

  tools/mutate.py                       every mutation of tools/mutations.txt
  tools/mutate.py --only NAME[,NAME]    the named ones (globs ok)
  tools/mutate.py --list                print the list and stop
  tools/mutate.py --subset-only         do not run the golden regression on survivors

For each mutation the script replaces one line of one source file (the line
holding the mutation's `from` text, which must occur exactly once in that
file), rebuilds (cmake --build BUILD -j2), and runs the tests in two stages:

  1. the unit and closed-form tests: the quick suite without the golden
     regression and the experiment checks (ctest -LE "long|workflow|slurm"
     -E GOLDEN_AND_SCRIPTS), or, when the mutation names `tests:`, only the
     ctest tests matching that regex (a fast subset chosen to catch it);
  2. if stage 1 passed: the golden regression (and the experiment checks).

A mutation is "caught" when stage 1 fails, "golden only" when only stage 2
fails, "survived" when both pass, "no build" when it does not compile (a
broken mutation: fix the list). The source file is restored after every
mutation (also on Ctrl-C), and the build is brought back to the unmutated
code at the end. Prints one line per mutation and the total; exit status 0
when every mutation was caught in stage 1, 1 otherwise, 2 for a bad list.

Run on purpose, not in CI: each mutation costs a rebuild of what depends on
the file and a test run (about 1 to 4 minutes each on 2 cores). Refuses to
start when a file it would mutate has uncommitted changes (they would be
tested as if they were the original). The list grows with each capability
that publishes a number: add a block to tools/mutations.txt.
"""
import argparse
import fnmatch
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LIST = os.path.join(ROOT, "tools", "mutations.txt")
# The quick suite's tests that are not unit or closed-form tests: the golden
# regression and the scripts that run whole experiments.
STAGE2 = "^(GoldenRegression|ResamplingSpeedupQuick|WorkflowRenderJob|ExperimentScripts)$"
QUICK_LABELS = "long|workflow|slurm"
KEYS = ("name", "file", "from", "to", "tests", "why")


class ListError(Exception):
    pass


def parse_list(path):
    """The mutations of `path`: blocks of `key: value` lines separated by
    blank lines; '#' starts a comment line. Keys: name, file, from, to
    (required), tests (a ctest -R regex, optional), why (optional)."""
    out, cur, start = [], {}, 0
    with open(path) as f:
        lines = f.read().split("\n")
    for no, raw in enumerate(lines + [""], 1):
        line = raw.rstrip()
        if line.startswith("#"):
            continue
        if not line.strip():
            if cur:
                out.append(check_block(path, start, cur))
                cur = {}
            continue
        key, sep, value = line.partition(":")
        if not sep or key.strip() not in KEYS:
            raise ListError("%s:%d: expected 'KEY: value' with KEY one of %s, got %r"
                            % (path, no, ", ".join(KEYS), line))
        if not cur:
            start = no
        # One space after the colon is the separator; the rest is the text.
        cur[key.strip()] = value[1:] if value.startswith(" ") else value
    names = [m["name"] for m in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ListError("%s: mutation names used twice: %s" % (path, ", ".join(dup)))
    return out


def check_block(path, start, m):
    for k in ("name", "file", "from", "to"):
        if k not in m:
            raise ListError("%s:%d: the mutation block lacks '%s:'" % (path, start, k))
    if m["from"] == m["to"]:
        raise ListError("%s:%d: %s: 'from' and 'to' are the same" % (path, start, m["name"]))
    src = os.path.join(ROOT, m["file"])
    if not os.path.isfile(src):
        raise ListError("%s:%d: %s: no file %s" % (path, start, m["name"], m["file"]))
    with open(src) as f:
        n = f.read().count(m["from"])
    if n != 1:
        raise ListError("%s:%d: %s: the 'from' text occurs %d times in %s (must be once)"
                        % (path, start, m["name"], n, m["file"]))
    m["line"] = start
    return m


def run(cmd, log, timeout=None):
    """Runs cmd, output appended to log; returns (exit status, seconds)."""
    t0 = time.monotonic()
    with open(log, "a") as f:
        f.write("$ %s\n" % " ".join(cmd))
        f.flush()
        try:
            rc = subprocess.run(cmd, cwd=ROOT, stdout=f, stderr=subprocess.STDOUT, timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            f.write("timed out after %s s\n" % timeout)
            rc = 124
    return rc, time.monotonic() - t0


def ctest(build, log, regex=None, exclude=None, timeout=600):
    cmd = ["ctest", "--test-dir", build, "-j2", "--timeout", "300", "-LE", QUICK_LABELS]
    if regex:
        cmd += ["-R", regex]
    if exclude:
        cmd += ["-E", exclude]
    return run(cmd, log, timeout)


def apply(m):
    """Mutates m's file; returns its original text (to restore)."""
    src = os.path.join(ROOT, m["file"])
    with open(src) as f:
        text = f.read()
    with open(src, "w") as f:
        f.write(text.replace(m["from"], m["to"], 1))
    return text


def restore(m, text):
    with open(os.path.join(ROOT, m["file"]), "w") as f:
        f.write(text)


def try_one(m, args, log):
    """Applies, rebuilds, tests, restores; returns (verdict, seconds)."""
    t0 = time.monotonic()
    original = apply(m)
    try:
        rc, _ = run(["cmake", "--build", args.build, "-j2"], log)
        if rc != 0:
            return "no build", time.monotonic() - t0
        rc, _ = ctest(args.build, log, regex=m.get("tests"), exclude=None if m.get("tests") else STAGE2)
        if rc != 0:
            return "caught", time.monotonic() - t0
        if args.subset_only:
            return "survived", time.monotonic() - t0
        rc, _ = ctest(args.build, log, regex=STAGE2)
        return ("golden only" if rc != 0 else "survived"), time.monotonic() - t0
    finally:
        restore(m, original)


def dirty_files(files):
    r = subprocess.run(["git", "status", "--porcelain", "--"] + sorted(files), cwd=ROOT, capture_output=True,
                       text=True)
    return [line[3:] for line in r.stdout.splitlines()]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=__doc__.split("\n", 2)[2],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--list-file", default=LIST, help="the mutations (default tools/mutations.txt)")
    ap.add_argument("--only", help="comma-separated mutation names (globs ok)")
    ap.add_argument("--list", action="store_true", help="print the mutations and stop")
    ap.add_argument("--subset-only", action="store_true", help="skip stage 2 (the golden regression)")
    ap.add_argument("--build", default=os.environ.get("PWSIM_BUILD_DIR", os.path.join(ROOT, "build")),
                    help="the build folder (default build/, or $PWSIM_BUILD_DIR)")
    ap.add_argument("--log", default=None, help="the build and test output (default BUILD/mutate.log)")
    args = ap.parse_args()
    try:
        muts = parse_list(args.list_file)
    except (ListError, OSError) as e:
        print("mutate.py: %s" % e, file=sys.stderr)
        return 2
    if args.only:
        globs = args.only.split(",")
        unknown = [g for g in globs if not any(fnmatch.fnmatchcase(m["name"], g) for m in muts)]
        if unknown:
            print("mutate.py: --only: no mutation named %s (names: %s)"
                  % (", ".join(unknown), ", ".join(m["name"] for m in muts)), file=sys.stderr)
            return 2
        muts = [m for m in muts if any(fnmatch.fnmatchcase(m["name"], g) for g in globs)]
    if args.list:
        for m in muts:
            print("%-28s %s  tests: %s" % (m["name"], m["file"], m.get("tests", "unit/closed-form quick suite")))
        return 0
    dirty = dirty_files({m["file"] for m in muts})
    if dirty:
        print("mutate.py: uncommitted changes in %s: commit or stash them first" % ", ".join(dirty),
              file=sys.stderr)
        return 2
    log = args.log or os.path.join(args.build, "mutate.log")
    open(log, "w").close()
    print("mutate.py: %d mutation(s) from %s; build and test output in %s" % (len(muts), args.list_file, log))
    results = []
    try:
        for m in muts:
            with open(log, "a") as f:
                f.write("\n==== %s (%s)\n" % (m["name"], m["file"]))
            verdict, secs = try_one(m, args, log)
            results.append((m, verdict))
            print("%-12s %-28s %-42s %5.0f s" % (verdict, m["name"], m["file"], secs), flush=True)
    finally:
        rc, _ = run(["cmake", "--build", args.build, "-j2"], log)  # the unmutated code again
        if rc != 0:
            print("mutate.py: the rebuild of the unmutated code failed (see %s)" % log, file=sys.stderr)
    caught = sum(v == "caught" for _, v in results)
    golden = [m["name"] for m, v in results if v == "golden only"]
    survived = [m["name"] for m, v in results if v == "survived"]
    broken = [m["name"] for m, v in results if v == "no build"]
    print("total: %d/%d caught by unit or closed-form tests; %d caught only by the golden regression or an "
          "experiment check%s; %d survived%s%s"
          % (caught, len(results), len(golden), (" (" + ", ".join(golden) + ")") if golden else "",
             len(survived), (" (" + ", ".join(survived) + ")") if survived else "",
             ("; %d did not build (%s)" % (len(broken), ", ".join(broken))) if broken else ""))
    return 0 if caught == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
