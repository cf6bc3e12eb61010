#!/usr/bin/python3
"""The user documentation's shape: README.md at most 200 lines, no page of
docs/ over 600, and no history in them: no "issue N" of this project and
no commit hashes, except in what the benchmark and check scripts generate
(docs/performance.md and docs/mimd-fidelity.md, and a page's blocks between
`<!-- NAME: begin -->` and `<!-- NAME: end -->`), where the commit a table
ran at belongs. Another project's issue named with its project ("SimGrid
issue 71") is a citation, not history.

Exit status 0 when every rule holds, 1 with one line a breach otherwise.
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GENERATED_PAGES = {"performance.md", "mimd-fidelity.md"}
CITED = re.compile(r"(SimGrid|sanitizers|OpenImageIO|VolPack|GLM|CLI11) issue \d+")
ISSUE = re.compile(r"\bissues? #?\d+", re.IGNORECASE)
# A hash: 7 to 40 hex digits with at least one letter and one digit.
HASH = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")


def outside_generated_blocks(lines):
    """(line number, text) of the lines not inside a generated block."""
    inside = False
    for n, line in enumerate(lines, 1):
        if re.search(r"<!-- [\w.]+: begin -->", line):
            inside = True
            continue
        if re.search(r"<!-- [\w.]+: end -->", line):
            inside = False
            continue
        if not inside:
            yield n, line


def breaches(path, limit):
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    name = os.path.relpath(path, ROOT)
    out = []
    if len(lines) > limit:
        out.append("%s: %d lines, more than %d" % (name, len(lines), limit))
    if os.path.basename(path) in GENERATED_PAGES:
        return out
    for n, line in outside_generated_blocks(lines):
        text = CITED.sub("", line)
        if ISSUE.search(text):
            out.append("%s:%d: an issue number: %s" % (name, n, line.strip()))
        m = HASH.search(text)
        if m:
            out.append("%s:%d: a commit hash %s: %s" % (name, n, m.group(0), line.strip()))
    return out


def main():
    found = breaches(os.path.join(ROOT, "README.md"), 200)
    docs = os.path.join(ROOT, "docs")
    for page in sorted(os.listdir(docs)):
        if page.endswith(".md"):
            found += breaches(os.path.join(docs, page), 600)
    for line in found:
        print(line)
    print("docs shape: %s" % ("%d breach(es)" % len(found) if found else "README and docs/ hold"))
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
