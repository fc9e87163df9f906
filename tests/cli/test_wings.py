#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The wings' rules (README, Layout), held against the code on every `make check`.

Each rule is a text search over src/ with comments and string literals blanked
out, so a word in a comment or a message does not count:
  - sensor/ and estimator/: no I/O, no allocation, no clock (bytes in, structs
    out; pure math): no malloc/calloc/realloc/free, no stdio streams, no
    clock_gettime/time();
  - only daemon/ and cli/ print or log: no printf/puts/perror/syslog and no
    stdout/stderr anywhere else (snprintf into a caller's buffer and fprintf
    into a file the code opened are not printing);
  - no function-local static buffer in library code (everything but cli/ and
    daemon/): gpsd's rule, it makes a function non-reentrant;
  - no function longer than 100 lines anywhere in src/ or drivers/ (the team splits past ~80);
  - include/radalign/ (the public API) includes no wing's private header;
  - every file of src/ sits in a wing, and feed.c is the only file that merges
    the sources by time (the only caller of a source's read op besides the
    drivers, the programs' dump tools and the simulator's live player);
  - radalignd links no simulator code (nm: no ra_sim_ / ra_simulate symbol).
usage: test_wings.py BUILD_DIR
"""
import os
import re
import subprocess
import sys
from tally import Tally

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
WINGS = {"sensor", "perceive", "core", "estimator", "job", "output", "diag", "daemon", "cli", "sim", "util"}
TALLY = Tally(sys.stdout)
check = TALLY.check


def blank(text):
    """Comments and string/char literals replaced by spaces, newlines kept."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (min(j, n) - i - 1) + (c if j < n else ""))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def sources(*dirs, exts=(".c", ".cpp", ".h")):
    for d in dirs:
        top = os.path.join(ROOT, d)
        for base, _, files in os.walk(top):
            for f in sorted(files):
                if f.endswith(exts):
                    p = os.path.join(base, f)
                    yield os.path.relpath(p, ROOT), blank(open(p, encoding="utf-8").read())


def hits(code, pattern):
    return [i + 1 for i, line in enumerate(code.split("\n")) if re.search(pattern, line)]


ALLOC_IO = r"\b(malloc|calloc|realloc|free|fopen|fdopen|fclose|fread|fwrite|fgets|getc|fputs|fputc|fprintf|printf|puts|perror|open|read|write|clock_gettime|time)\s*\("
PRINT = r"(\b(printf|vprintf|puts|perror|syslog|vsyslog)\s*\(|\bstd(out|err)\b|std::c(out|err)\b)"
FN_STATIC = re.compile(r"^\s+static\s+(?!const\b|inline\b)[^()]*[;=]")


def rule_pure():
    for wing in ("sensor", "estimator"):
        for path, code in sources("src/" + wing):
            lines = hits(code, ALLOC_IO)
            check(not lines, f"{path}:{lines[:5]}: {wing}/ does I/O, allocates or reads the clock")


def rule_print():
    for path, code in sources("src", "drivers"):
        wing = path.split("/")[1] if path.startswith("src/") else "drivers"
        if wing in ("daemon", "cli"):
            continue
        lines = hits(code, PRINT)
        check(not lines, f"{path}:{lines[:5]}: prints (only daemon/ and cli/ may)")


def rule_static():
    for path, code in sources("src", "drivers", exts=(".c", ".cpp")):
        wing = path.split("/")[1] if path.startswith("src/") else "drivers"
        if wing in ("daemon", "cli"):
            continue
        depth, bad = 0, []
        for i, line in enumerate(code.split("\n")):
            if depth > 0 and FN_STATIC.match(line):
                bad.append(i + 1)
            depth += line.count("{") - line.count("}")
        check(not bad, f"{path}:{bad[:5]}: function-local static in library code")


def functions(code):
    """(name, first line, length) of each function body: the house style opens
    and closes a function's body at column 0 (inside extern "C" too)."""
    lines, start, name = code.split("\n"), None, "?"
    for i, line in enumerate(lines):
        if start is None and line.startswith("{"):
            j = i - 1
            while j > 0 and "(" not in lines[j]:
                j -= 1
            m = re.search(r"([A-Za-z_][A-Za-z_0-9:]*)\s*\(", lines[j]) if j >= 0 else None
            name, start = (m.group(1) if m else "?"), i
        elif start is not None and line.startswith("}"):
            yield name, start + 1, i - start + 1
            start = None


def rule_length():
    longest = (0, "")
    for path, code in sources("src", "drivers", exts=(".c", ".cpp")):
        for name, first, n in functions(code):
            check(n <= 100, f"{path}:{first}: {name} is {n} lines (at most 100)")
            longest = max(longest, (n, f"{path}:{name}"))
    print(f"the longest function: {longest[1]}, {longest[0]} lines")


def rule_public():
    for path, code in sources("include/radalign"):
        raw = open(os.path.join(ROOT, path), encoding="utf-8").read()
        priv = re.findall(r'#include\s+"((?!radalign/)[a-z_]+/[a-z_]+\.h)"', raw)
        check(not priv, f"{path}: the public API includes private headers {priv}")


def rule_layout():
    for f in sorted(os.listdir(os.path.join(ROOT, "src"))):
        check(f in WINGS, f"src/{f}: not a wing (README, Layout)")
    # a source's read op is called by feed.c only (the drivers implement it;
    # the dump tools and the simulator's live player read one source alone)
    allowed = {"src/core/feed.c"}
    for path, code in sources("src", exts=(".c", ".cpp")):
        if path.split("/")[1] in ("cli", "sim") or path in allowed:
            continue
        lines = hits(code, r"\bops->read\s*\(")
        check(not lines, f"{path}:{lines[:5]}: reads a source outside feed.c (the one merge by time)")


def rule_link(build):
    prog = os.path.join(build, "radalignd")
    if not os.path.exists(prog):
        check(False, f"{prog}: not built")
        return
    out = subprocess.run(["nm", "-C", prog], capture_output=True, text=True).stdout
    sim = [l.split()[-1] for l in out.splitlines() if re.search(r" [TtDdBb] (ra_sim_|ra_simulate|ra_scenario_)", l)]
    check(not sim, f"radalignd links simulator code: {sim[:5]}")


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else "build"
    rule_pure()
    rule_print()
    rule_static()
    rule_length()
    rule_public()
    rule_layout()
    rule_link(build)
    return TALLY.done()


if __name__ == "__main__":
    sys.exit(main())
