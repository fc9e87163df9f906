# SPDX-License-Identifier: Apache-2.0
"""The Python tests' counters and their last line, "N passed, N failed", which
tests/run.sh counts: each script makes one Tally, calls check() per assertion
and ends on sys.exit(tally.done())."""
import sys


class Tally:
    def __init__(self, stream=sys.stderr):
        self.passed = self.failed = 0
        self.stream = stream  # where a failure's line goes ("FAIL: what")

    def check(self, cond, what):
        """Count one assertion; a failed one is printed with what it was. Returns cond as a bool."""
        if cond:
            self.passed += 1
        else:
            self.failed += 1
            print("FAIL:", what, file=self.stream, flush=True)
        return bool(cond)

    def done(self):
        """Print the summary line; the exit status: 0 when nothing failed."""
        print("%d passed, %d failed" % (self.passed, self.failed), flush=True)
        return 1 if self.failed else 0
