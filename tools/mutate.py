#!/usr/bin/python3
"""One-line mutations of the code that decides published numbers, one at a time.

  tools/mutate.py                       every mutation of tools/mutations.txt
  tools/mutate.py --only NAME[,NAME]    the named ones (globs ok)
  tools/mutate.py --list                print the list and stop
  tools/mutate.py --subset-only         do not run the golden regression on survivors
  tools/mutate.py --full                stage 1 is the whole unit suite for every mutation
  tools/mutate.py --always-golden       stage 2 also for caught mutations

For each mutation the script replaces one line of one source file (the line
holding the mutation's `from` text, which must occur exactly once in that
file), rebuilds (cmake --build BUILD -j2), and runs the tests in two stages:

  1. the unit and closed-form tests: the quick suite without the golden
     regression and the experiment checks (ctest -LE "long|workflow|slurm"
     -E GOLDEN_AND_SCRIPTS), or, when the mutation names `tests:`, only the
     ctest tests matching that regex (a fast subset chosen to catch it);
  2. if stage 1 passed: the golden regression (and the experiment checks).

First a control run: the unmutated code must build and pass every stage
the mutations will run (else a failure would count as a catch); a `tests:`
regex that matches no test is an error, not a pass.

A mutation is "caught" when stage 1 fails, "golden only" when only stage 2
fails, "survived" when both pass, "no build" when it does not compile (a
broken mutation: fix the list). The source file is restored after every
mutation (also on Ctrl-C), and the build is brought back to the unmutated
code at the end. Prints one line per mutation (verdict, name, seconds, the
tests that failed) and the total; exit status 0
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
import re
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
    """Runs cmd, output appended to log; returns (exit status, its output)."""
    with open(log, "a") as f:
        f.write("$ %s\n" % " ".join(cmd))
    try:
        p = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           timeout=timeout)
        rc, out = p.returncode, p.stdout
    except subprocess.TimeoutExpired as e:
        rc, out = 124, (e.stdout or b"").decode(errors="replace") + "\ntimed out after %s s\n" % timeout
    with open(log, "a") as f:
        f.write(out)
    return rc, out


def ctest(build, log, regex=None, exclude=None, timeout=3600):
    """The quick suite's tests matching regex (all without), less exclude:
    (passed, the names of the tests that failed). Matching no test is an
    error (a `tests:` regex that names nothing would catch nothing)."""
    cmd = ["ctest", "--test-dir", build, "-j2", "--timeout", "300", "--no-tests=error", "-LE", QUICK_LABELS]
    if regex:
        cmd += ["-R", regex]
    if exclude:
        cmd += ["-E", exclude]
    rc, out = run(cmd, log, timeout)
    failed = re.findall(r"^\s*\d+ - (\S+) \((?:Failed|Timeout|SEGFAULT|Subprocess|Exception|Not Run)", out, re.M)
    if rc != 0 and not failed:
        failed = ["(ctest exit status %d)" % rc]
    return rc == 0, failed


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


def stage1(m, args, log):
    """Stage 1 of mutation m: (passed, failed test names)."""
    if m.get("tests") and not args.full:
        return ctest(args.build, log, regex=m["tests"])
    return ctest(args.build, log, exclude=STAGE2)


def try_one(m, args, log):
    """Applies, rebuilds, tests, restores; returns (verdict, the tests that
    failed, seconds)."""
    t0 = time.monotonic()
    original = apply(m)
    try:
        rc, _ = run(["cmake", "--build", args.build, "-j2"], log)
        if rc != 0:
            return "no build", [], time.monotonic() - t0
        ok, failed = stage1(m, args, log)
        if not ok and not args.always_golden:
            return "caught", failed, time.monotonic() - t0
        if args.subset_only:
            return ("caught" if not ok else "survived"), failed, time.monotonic() - t0
        ok2, failed2 = ctest(args.build, log, regex=STAGE2)
        verdict = "caught" if not ok else "golden only" if not ok2 else "survived"
        return verdict, failed + failed2, time.monotonic() - t0
    finally:
        restore(m, original)


def control(muts, args, log):
    """The unmutated build passes every stage a mutation will run: else a
    failure would be counted as a catch. Returns the failing tests."""
    rc, _ = run(["cmake", "--build", args.build, "-j2"], log)
    if rc != 0:
        return ["(the unmutated code does not build)"]
    failed = []
    for regex in sorted({m.get("tests") if not args.full else None for m in muts}, key=str):
        ok, f = ctest(args.build, log, regex=regex, exclude=None if regex else STAGE2)
        failed += f
    if not args.subset_only:
        failed += ctest(args.build, log, regex=STAGE2)[1]
    return failed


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
    ap.add_argument("--full", action="store_true",
                    help="stage 1 is the quick suite without the golden regression for every mutation "
                         "(ignore the list's tests: subsets)")
    ap.add_argument("--always-golden", action="store_true",
                    help="run stage 2 also for mutations stage 1 caught (does the golden regression see them too?)")
    ap.add_argument("--no-control", action="store_true",
                    help="skip the control run of the unmutated code (only when it was just run)")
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
    if not args.no_control:
        with open(log, "a") as f:
            f.write("\n==== control: the unmutated code\n")
        bad = control(muts, args, log)
        if bad:
            print("mutate.py: the unmutated code fails %s: fix that first (see %s)" % (", ".join(bad), log),
                  file=sys.stderr)
            return 1
        print("control: the unmutated code passes every stage")
    results = []
    try:
        for m in muts:
            with open(log, "a") as f:
                f.write("\n==== %s (%s)\n" % (m["name"], m["file"]))
            verdict, failed, secs = try_one(m, args, log)
            results.append((m, verdict))
            shown = ", ".join(failed[:4]) + (" and %d more" % (len(failed) - 4) if len(failed) > 4 else "")
            print("%-12s %-32s %5.0f s  %s" % (verdict, m["name"], secs, shown), flush=True)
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
