#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""A classic pcap's records of its first SECONDS, whole: the capture of a
session cut short. The tests' runs with too few poses take it: radalign check
then registers the session again from 8 starts, each a pass over the whole
capture, which over a full one cost them more than a whole check.

usage: cut_pcap.py SRC DST SECONDS
"""
import struct
import sys


def cut(src, dst, seconds):
    with open(src, "rb") as f, open(dst, "wb") as out:
        h = f.read(24)
        # the magic as little-endian (microseconds or nanoseconds), else big
        e = "<" if h[:4] in (b"\xd4\xc3\xb2\xa1", b"\x4d\x3c\xb2\xa1") else ">"
        out.write(h)
        t0 = None
        while len(r := f.read(16)) == 16:
            ts, _, cap, _ = struct.unpack(e + "IIII", r)
            t0 = ts if t0 is None else t0
            if ts >= t0 + seconds:
                break
            out.write(r + f.read(cap))


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__.strip().splitlines()[-1])
    cut(sys.argv[1], sys.argv[2], float(sys.argv[3]))
