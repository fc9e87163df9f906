# SPDX-License-Identifier: Apache-2.0
"""The VM tier's systemd boot: small helpers, the standard library only (the
guest's python3 is the host's).

  config DEFAULT.json            the test's radalign.json from the shipped one
  extract PCAP SIZE N            the first N UDP payloads of SIZE bytes, concatenated
  lidar FILE SRC DST PORT DELAY  send FILE's datagrams from SRC to DST:PORT, 10 a
                                 second, for ever, from DELAY s after PORT is bound
  send FILE PORT SRC,DST,N...    send N of FILE's datagrams from SRC to DST:PORT, for
                                 each triple in turn
  gpiowatch VALUE_FILE OUT       log "MONOTONIC_US VALUE" at each change of VALUE_FILE
  sensors VALUE_FILE OUT FILE SRC DST PORT DELAY
                                 gpiowatch and lidar in one process (one start-up of
                                 Python, seconds under TCG); and send on request: the
                                 triples written to OUT.send-request, then
                                 OUT.send-done when they are sent
"""
import json
import os
import socket
import struct
import sys
import threading
import time

SIZE = 1206  # a Velodyne data packet


def config(path):
    c = json.load(open(path))
    d = c.setdefault("daemon", {})
    d["can_interface"] = "vcan0"
    # the LiDAR streams from its factory address: the unit's IPAddressAllow=
    # and the shipped daemon.lidar_source already name it
    assert d.get("lidar_source") == "192.168.1.201", d
    d["sensor_timeout_ms"] = 5000
    d["gpio"] = {"chip": "radalign-sim", "name": "RADAR_ALIGN_OK"}
    json.dump(c, sys.stdout, indent=1)
    print()


def extract(path, size, n):
    """UDP payloads of a classic pcap (Ethernet, IPv4)."""
    data = open(path, "rb").read()
    order = "<" if data[:4] == b"\xd4\xc3\xb2\xa1" else ">"
    off, out = 24, []
    while off + 16 <= len(data) and len(out) < n:
        incl = struct.unpack(order + "I", data[off + 8:off + 12])[0]
        pkt = data[off + 16:off + 16 + incl]
        off += 16 + incl
        if len(pkt) < 42 or pkt[12:14] != b"\x08\x00" or pkt[23] != 17:
            continue
        ihl = (pkt[14] & 15) * 4
        payload = pkt[14 + ihl + 8:]
        if len(payload) == size:
            out.append(payload)
    sys.stdout.buffer.write(b"".join(out))


def datagrams(path):
    d = open(path, "rb").read()
    return [d[i:i + SIZE] for i in range(0, len(d) - SIZE + 1, SIZE)]


def sender(src):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind((src, 0))
    return s


def port_bound(port):
    want = ":%04X" % port
    with open("/proc/net/udp") as f:
        return any(line.split()[1].endswith(want) for line in f.readlines()[1:])


def lidar(path, src, dst, port, delay):
    pk, s = datagrams(path), sender(src)
    while not port_bound(port):
        time.sleep(0.05)
    time.sleep(delay)
    k = 0
    while True:
        s.sendto(pk[k % len(pk)], (dst, port))
        k += 1
        time.sleep(0.1)


def send(path, port, triples):
    pk = datagrams(path)
    for t in triples:
        src, dst, n = t.split(",")
        s = sender(src)
        for k in range(int(n)):
            s.sendto(pk[k % len(pk)], (dst, port))
            time.sleep(0.005)
        s.close()


def notify_ready():
    a = os.environ.get("NOTIFY_SOCKET")
    if not a:
        return
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    s.sendto(b"READY=1", "\0" + a[1:] if a[0] == "@" else a)


def gpiowatch(value, out, requests=None):
    last = None
    with open(out, "a") as o:
        while True:
            if requests and os.path.exists(requests[1]):
                req = requests[1]
                with open(req) as f:
                    send(requests[0], requests[2], f.read().split())
                os.rename(req, out + ".send-done")
            with open(value) as f:
                v = f.read().strip()
            if v != last:
                o.write("%d %s\n" % (time.clock_gettime_ns(time.CLOCK_MONOTONIC) // 1000, v))
                o.flush()
                if last is None:
                    notify_ready()
                last = v
            time.sleep(0.01)


def main(a):
    if a[0] == "config":
        config(a[1])
    elif a[0] == "extract":
        extract(a[1], int(a[2]), int(a[3]))
    elif a[0] == "lidar":
        lidar(a[1], a[2], a[3], int(a[4]), float(a[5]))
    elif a[0] == "send":
        send(a[1], int(a[2]), a[3:])
    elif a[0] == "gpiowatch":
        gpiowatch(a[1], a[2])
    elif a[0] == "sensors":
        threading.Thread(target=lidar, args=(a[3], a[4], a[5], int(a[6]), float(a[7])), daemon=True).start()
        gpiowatch(a[1], a[2], (a[3], a[2] + ".send-request", int(a[6])))
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
