#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""report.html in a real browser: headless Chromium (Debian's `chromium`).

A small simulated session goes through `radalign check`; its report.html is
opened in headless Chromium driven over the DevTools protocol on a pipe
(--remote-debugging-pipe: NUL-terminated JSON on fds 3 and 4, standard
library only). Asserted: no console error, no uncaught exception and no
browser log error; no request other than the file itself (requests to
http(s) are failed by the Fetch domain, so nothing leaves the machine, and
the HTML has no external src/href/url(), no script); the DOM has the
verdict (matching report.json, in its colour, visible), pitch and roll with
σ, the MAN baseline (greyed, pitch and roll without σ or verdict), the header
(time, vehicle, radar, operator, software, the config's SHA-256, as
report.json's `header`), the calibration table (step 1, step 2, final with σ),
the identifiability verdict and the twelve SVG figures with their marks, every
axis at 1-2-5 ticks; printed (print media at A4's width), the verdict and the
correction are on page 1; a
viewport screenshot is a PNG of the requested size, decoded here (zlib), not
blank, with the verdict's colour in it, and a full-page screenshot has every
figure painted (not blank inside its box).

Then the detectors are shown to work on broken copies of the report: an
injected console.error, a throwing script, a syntax error, a NaN in an SVG
attribute (a console error without any script), an external image and a
page that paints nothing must each be caught.

usage: test_report_html.py BUILD_DIR [--html FILE] [--keep DIR]
  --html FILE  check FILE (and report.json beside it, if any) instead of a
               report made here; the controls are not run
  --keep DIR   write the screenshots (viewport.png, page.png) to DIR
Environment: RADALIGN_CHROMIUM (default: chromium on PATH).
"""
import base64
import json
import os
import re
import select
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib
from tally import Tally

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
import cut_pcap  # noqa: E402  (tests/tools/cut_pcap.py)

TALLY = Tally()
check = TALLY.check
T0 = time.monotonic()
VIEW_W, VIEW_H = 1000, 1400


def done():
    print("(%.1f s)" % (time.monotonic() - T0))
    sys.exit(TALLY.done())


# ---------------------------------------------------------------- PNG ----

def png_decode(data):
    """(width, height, channels, rows) of an 8-bit non-interlaced PNG; rows
    are bytes of width*channels. Raises ValueError for anything else."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG signature")
    pos, idat, ihdr, seen_end = 8, [], None, False
    while pos + 8 <= len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        crc = data[pos + 8 + n:pos + 12 + n]
        if len(body) != n or len(crc) != 4:
            raise ValueError("truncated chunk %r" % kind)
        if zlib.crc32(kind + body) != struct.unpack(">I", crc)[0]:
            raise ValueError("bad CRC in chunk %r" % kind)
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            seen_end = True
            break
        pos += 12 + n
    if not ihdr or not idat or not seen_end:
        raise ValueError("missing IHDR, IDAT or IEND")
    w, h, depth, ctype, _, _, interlace = ihdr
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(ctype)
    if depth != 8 or channels is None or interlace:
        raise ValueError("unsupported PNG: depth %d, colour type %d, interlace %d" % (depth, ctype, interlace))
    raw = zlib.decompress(b"".join(idat))
    stride = w * channels
    if len(raw) != h * (stride + 1):
        raise ValueError("image data is %d bytes, want %d" % (len(raw), h * (stride + 1)))
    rows, prev = [], bytearray(stride)
    bpp = channels
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if f == 0:
            pass
        elif f == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 255
        elif f == 2:
            for i in range(stride):
                line[i] = (line[i] + prev[i]) & 255
        elif f == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif f == 4:
            for i in range(stride):
                a = line[i - bpp] if i >= bpp else 0
                b = prev[i]
                c = prev[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        else:
            raise ValueError("bad filter %d in row %d" % (f, y))
        rows.append(bytes(line))
        prev = line
    return w, h, channels, rows


def pixels(img, box=None):
    """The RGB triples (as 3-byte strings) of an image or a box (x0, y0, x1, y1) of it."""
    w, h, ch, rows = img
    x0, y0, x1, y1 = box or (0, 0, w, h)
    x0, y0, x1, y1 = max(0, int(x0)), max(0, int(y0)), min(w, int(x1)), min(h, int(y1))
    for y in range(y0, y1):
        r = rows[y]
        for x in range(x0, x1):
            i = x * ch
            yield r[i:i + 3] if ch >= 3 else r[i:i + 1] * 3


def paint_stats(img, box=None):
    """(pixels, distinct colours, share that is not white)."""
    n = nonwhite = 0
    colours = set()
    for p in pixels(img, box):
        n += 1
        colours.add(p)
        if p != b"\xff\xff\xff":
            nonwhite += 1
    return n, len(colours), (nonwhite / n if n else 0.0)


def count_colour(img, rgb, tol=0):
    k = 0
    for p in pixels(img):
        if abs(p[0] - rgb[0]) <= tol and abs(p[1] - rgb[1]) <= tol and abs(p[2] - rgb[2]) <= tol:
            k += 1
    return k


# ----------------------------------------------------- DevTools on a pipe --

class Browser:
    """Headless Chromium with --remote-debugging-pipe: it reads commands on
    fd 3 and writes replies and events on fd 4, each a JSON text ended by NUL."""

    def __init__(self, exe, profile, log_path):
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()

        def fds():  # in the child: our pipe ends as fds 3 and 4
            a, b = os.dup(to_child_r), os.dup(from_child_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.log = open(log_path, "wb")
        args = [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                "--no-first-run", "--no-default-browser-check", "--disable-extensions", "--disable-sync",
                "--disable-component-update", "--disable-default-apps", "--mute-audio", "--hide-scrollbars",
                "--host-resolver-rules=MAP * ~NOTFOUND", "--user-data-dir=" + profile,
                "--window-size=%d,%d" % (VIEW_W, VIEW_H), "--remote-debugging-pipe", "about:blank"]
        self.proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=self.log, stderr=self.log,
                                     close_fds=False, preexec_fn=fds)
        os.close(to_child_r)
        os.close(from_child_w)
        self.buf = b""
        self.next_id = 0
        self.events = []  # (sessionId, method, params) not yet taken
        self.version = self.call("Browser.getVersion")

    def close(self):
        try:
            self.call("Browser.close", timeout=5)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()  # only the browser this test started, by its pid
            self.proc.wait()
        for fd in (self.to_child, self.from_child):
            try:
                os.close(fd)
            except OSError:
                pass
        self.log.close()

    def send(self, method, params=None, session=None):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        data = json.dumps(msg).encode() + b"\0"
        while data:
            data = data[os.write(self.to_child, data):]
        return self.next_id

    def _read_one(self, deadline):
        while b"\0" not in self.buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no message from the browser in time")
            r, _, _ = select.select([self.from_child], [], [], left)
            if r:
                chunk = os.read(self.from_child, 1 << 20)
                if not chunk:
                    raise EOFError("the browser closed its DevTools pipe (exit status %s)" % self.proc.poll())
                self.buf += chunk
        line, self.buf = self.buf.split(b"\0", 1)
        msg = json.loads(line)
        if msg.get("method") == "Fetch.requestPaused":
            # nothing leaves the machine: every intercepted (http, https) request is failed here
            self.send("Fetch.failRequest", {"requestId": msg["params"]["requestId"], "errorReason": "BlockedByClient"},
                      msg.get("sessionId"))
        return msg

    def call(self, method, params=None, session=None, timeout=30):
        want = self.send(method, params, session)
        deadline = time.monotonic() + timeout
        while True:
            msg = self._read_one(deadline)
            if msg.get("id") == want:
                if "error" in msg:
                    raise RuntimeError("%s: %s" % (method, msg["error"]))
                return msg.get("result", {})
            if "method" in msg:
                self.events.append((msg.get("sessionId"), msg["method"], msg.get("params", {})))

    def wait_event(self, session, method, timeout=30):
        deadline = time.monotonic() + timeout
        while True:
            for i, (s, m, p) in enumerate(self.events):
                if s == session and m == method:
                    return p
            msg = self._read_one(deadline)
            if "method" in msg:
                self.events.append((msg.get("sessionId"), msg["method"], msg.get("params", {})))

    def take_events(self, session):
        mine = [(m, p) for s, m, p in self.events if s == session]
        self.events = [e for e in self.events if e[0] != session]
        return mine

    def evaluate(self, session, expr):
        r = self.call("Runtime.evaluate", {"expression": expr, "returnByValue": True, "awaitPromise": True}, session)
        if "exceptionDetails" in r:
            raise RuntimeError("evaluate: %s" % r["exceptionDetails"])
        return r["result"].get("value")


def open_page(br, path, dom_js=None, full_page=False):
    """Load a file in a new tab; return what was seen: console errors,
    exceptions, log errors, warnings, requested URLs, DOM facts, the
    viewport screenshot (PNG bytes) and, if asked, a full-page one."""
    target = br.call("Target.createTarget", {"url": "about:blank"})["targetId"]
    sess = br.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    for m in ("Runtime.enable", "Log.enable", "Network.enable", "Page.enable"):
        br.call(m, session=sess)
    br.call("Fetch.enable", {"patterns": [{"urlPattern": "http://*"}, {"urlPattern": "https://*"},
                                          {"urlPattern": "ws://*"}, {"urlPattern": "wss://*"}]}, sess)
    br.call("Emulation.setDeviceMetricsOverride",
            {"width": VIEW_W, "height": VIEW_H, "deviceScaleFactor": 1, "mobile": False}, sess)
    url = "file://" + os.path.abspath(path)
    nav = br.call("Page.navigate", {"url": url}, sess)
    seen = {"url": url, "nav_error": nav.get("errorText")}
    br.wait_event(sess, "Page.loadEventFired")
    # let anything queued after load (timers, a frame) run and report
    br.evaluate(sess, "new Promise(r => requestAnimationFrame(() => setTimeout(r, 100)))")
    seen["dom"] = br.evaluate(sess, dom_js) if dom_js else None
    shot = br.call("Page.captureScreenshot", {"format": "png"}, sess)
    seen["viewport_png"] = base64.b64decode(shot["data"])
    if full_page:
        m = br.call("Page.getLayoutMetrics", session=sess)["cssContentSize"]
        seen["page_size"] = (int(m["width"]), int(m["height"]))
        shot = br.call("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True,
                                                  "clip": {"x": 0, "y": 0, "width": m["width"],
                                                           "height": m["height"], "scale": 1}}, sess)
        seen["page_png"] = base64.b64decode(shot["data"])
    # one more round trip so every event sent before it has arrived
    br.evaluate(sess, "1")
    errors, warnings, requests = [], [], []
    for m, p in br.take_events(sess):
        if m == "Runtime.consoleAPICalled":
            text = " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", []))
            if p.get("type") in ("error", "assert"):
                errors.append("console.%s: %s" % (p["type"], text))
            elif p.get("type") == "warning":
                warnings.append("console.warn: " + text)
        elif m == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            errors.append("exception: %s %s" % (d.get("text", ""), d.get("exception", {}).get("description", "")))
        elif m == "Log.entryAdded":
            e = p.get("entry", {})
            if e.get("level") == "error":
                errors.append("log (%s): %s %s" % (e.get("source"), e.get("text"), e.get("url", "")))
            elif e.get("level") == "warning":
                warnings.append("log (%s): %s" % (e.get("source"), e.get("text")))
        elif m == "Network.requestWillBeSent":
            requests.append(p["request"]["url"])
        elif m == "Fetch.requestPaused":
            requests.append(p["request"]["url"])
    seen.update(errors=errors, warnings=warnings, requests=sorted(set(requests)))
    br.call("Target.closeTarget", {"targetId": target})
    return seen


DOM_JS = r"""
(() => {
  const vis = e => { if (!e) return false; const r = e.getBoundingClientRect(); const s = getComputedStyle(e);
    return r.width > 0 && r.height > 0 && s.visibility !== 'hidden' && s.display !== 'none' && s.opacity !== '0'; };
  const text = e => e ? e.textContent.replace(/\s+/g, ' ').trim() : null;
  const v = document.querySelector('.v');
  const ps = [...document.querySelectorAll('p')].map(text);
  const table = document.querySelector('table#calibration');
  const vb = document.querySelector('#verdict'), fim = document.querySelector('#fim');
  const methods = [...document.querySelectorAll('#verdict table#methods tr[data-method]')].map(r =>
    ({method: r.dataset.method, cells: [...r.cells].map(text)}));
  const svgs = [...document.querySelectorAll('svg')].map(s => {
    const r = s.getBoundingClientRect();
    // text sticking out of its plot (clipped there), rotated labels included
    const out = [...s.querySelectorAll('text')].filter(t => { const b = t.getBoundingClientRect();
      return b.left < r.left - 0.5 || b.top < r.top - 0.5 || b.right > r.right + 0.5 || b.bottom > r.bottom + 0.5; })
      .map(t => text(t));
    const pl = s.querySelector('polyline');
    return {title: text(s.querySelector('text')), box: [r.left + scrollX, r.top + scrollY, r.right + scrollX, r.bottom + scrollY],
            rects: s.querySelectorAll('rect').length, circles: s.querySelectorAll('circle').length,
            polylines: [...s.querySelectorAll('polyline')].map(p => p.points.numberOfItems),
            legends: [...s.querySelectorAll('text[fill]')].map(t => [text(t), t.getAttribute('fill')]),
            beyond: [...s.querySelectorAll('text.beyond')].map(t => [t.dataset.side, +t.dataset.count]),
            xticks: [...s.querySelectorAll('text.tick.tx')].map(text),
            yticks: [...s.querySelectorAll('text.tick.ty')].map(text),
            clipped_text: out};
  });
  return {title: document.title, h1: text(document.querySelector('h1')),
          verdict: text(v), verdict_visible: vis(v), verdict_colour: v ? getComputedStyle(v).color : null,
          verdict_size: v ? parseFloat(getComputedStyle(v).fontSize) : 0,
          h2: [...document.querySelectorAll('h2')].map(text), paragraphs: ps,
          rows: table ? [...table.rows].map(r => [...r.cells].map(text)) : [],
          verdict_in_block: !!(vb && v && vb.contains(v)), methods,
          fim: fim ? {text: text(fim), visible: vis(fim), top: fim.getBoundingClientRect().top + scrollY,
                      rank: text(fim.querySelector('.rank')), cond: text(fim.querySelector('.cond')),
                      poor: [...fim.querySelectorAll('.poor')].map(text)} : null,
          calib_top: table ? table.getBoundingClientRect().top + scrollY : null,
          header: Object.fromEntries([...document.querySelectorAll('#header > div[id^=hdr-]')].map(e =>
            [e.id.slice(4), text(e.querySelector('.val'))])),
          header_top: (e => e ? e.getBoundingClientRect().top + scrollY : null)(document.querySelector('#header')),
          verdict_top: vb ? vb.getBoundingClientRect().top + scrollY : null,
          man_row: (e => e ? {cls: e.className, colour: getComputedStyle(e.cells[1]).color, text: text(e)} : null)(
            document.querySelector('#methods tr[data-method=man]')),
          svgs, scripts: document.scripts.length, body_text_len: document.body ? document.body.innerText.length : 0,
          doc_width: document.documentElement.scrollWidth, view_width: innerWidth};
})()
"""

FIGURES = ["Reprojection error", "RCS against elevation", "Target positions",
           "Bootstrap: radar pitch against the ground", "Bootstrap: radar roll against the ground",
           "Bootstrap: p_z after step 1", "Bootstrap: p_z after step 2",
           "Bootstrap: theta_y after step 1", "Bootstrap: theta_y after step 2",
           "Bootstrap: theta_x after step 1", "Bootstrap: theta_x after step 2",
           "Drive: the ground normal"]
BOOT_FIGURES = [f for f in FIGURES if f.startswith("Bootstrap")]

# what print media lays out: page 1 of A4 (12 mm margins) at 96 px per inch
MM = 96 / 25.4
A4_W, A4_H = round((210 - 24) * MM), round((297 - 24) * MM)
PRINT_JS = r"""
(() => {
  const r = s => { const e = document.querySelector(s); if (!e) return null; const b = e.getBoundingClientRect();
    return {top: b.top + scrollY, bottom: b.bottom + scrollY}; };
  const rules = [...document.styleSheets].flatMap(sh => [...sh.cssRules]);
  const print = rules.filter(x => x instanceof CSSMediaRule && x.media.mediaText.includes('print'));
  const page = print.flatMap(m => [...m.cssRules]).filter(x => x instanceof CSSPageRule).map(x => x.style.size);
  return {print_media: matchMedia('print').matches, n_print_rules: print.length, page_size: page,
          verdict: r('#verdict'), correction: r('#correction'), header: r('#header'),
          reason: r('#reason'), next: r('#next'),
          doc_width: document.documentElement.scrollWidth, view_width: innerWidth};
})()
"""


def nice_ticks(labels):
    """Why a list of tick labels is not 1-2-5 (None when it is): evenly
    spaced numbers whose step is 1, 2 or 5 times a power of ten, each a
    multiple of it."""
    try:
        v = [float(x) for x in labels]
    except ValueError:
        return "not numbers: %s" % labels
    if len(v) < 2:
        return "fewer than two ticks: %s" % labels
    step = v[1] - v[0]
    if step <= 0 or any(abs((b - a) - step) > 1e-6 * step for a, b in zip(v, v[1:])):
        return "not evenly spaced: %s" % labels
    e = 10 ** __import__("math").floor(__import__("math").log10(step) + 1e-9)
    if min(abs(step / e - m) for m in (1, 2, 5)) > 1e-6:
        return "step %g is not 1, 2 or 5 x 10^k: %s" % (step, labels)
    if any(abs(x / step - round(x / step)) > 1e-6 for x in v):
        return "not multiples of the step %g: %s" % (step, labels)
    return None

EXTERNAL = re.compile(r"""(?:\b(?:src|href|xlink:href|action|poster|srcset|data)\s*=\s*["']?\s*(?:[a-z][a-z0-9+.-]*:)?//)"""
                      r"""|url\(\s*["']?\s*(?:[a-z][a-z0-9+.-]*:)?//|@import|<script|<link\b|<iframe|<object|<embed""",
                      re.I)


def rgb_of(css):
    m = re.match(r"rgba?\((\d+),\s*(\d+),\s*(\d+)", css or "")
    return tuple(int(g) for g in m.groups()) if m else None


def overlaps(a, b):
    """Two boxes [x0, y0, x1, y1] share an area (touching edges do not count)."""
    return min(a[2], b[2]) - max(a[0], b[0]) > 0.5 and min(a[3], b[3]) - max(a[1], b[1]) > 0.5


def layout_problems(svgs, d):
    """What is wrong with the figures' layout: overlapping figures, figures
    outside the window, a page wider than the window."""
    bad = ["overlap: %s / %s" % (a["title"], b["title"]) for i, a in enumerate(svgs) for b in svgs[i + 1:]
           if overlaps(a["box"], b["box"])]
    bad += ["outside the window: %s" % s["title"] for s in svgs
            if s["box"][2] > d["view_width"] + 0.5 or s["box"][0] < -0.5]
    if d["doc_width"] > d["view_width"]:
        bad.append("page %d px wide" % d["doc_width"])
    return bad


def layout_ok(svgs, d, width):
    bad = layout_problems(svgs, d)
    check(not bad, "layout at %d px: %s" % (width, bad))


LAYOUT_WIDTHS = (1280, 800, 600)


def check_layout(br, html, keep):
    """The figures at other window widths: none overlapping, none cut off."""
    global VIEW_W
    saved = VIEW_W
    try:
        for w in LAYOUT_WIDTHS:
            VIEW_W = w
            seen = open_page(br, html, DOM_JS, full_page=bool(keep))
            d = seen["dom"]
            check(len(d["svgs"]) == len(FIGURES), "at %d px: %d figures" % (w, len(d["svgs"])))
            layout_ok(d["svgs"], d, w)
            rows = sorted({round(s["box"][1]) for s in d["svgs"]})
            print("layout at %d px: %d figures in %d rows" % (w, len(d["svgs"]), len(rows)))
            if keep:
                os.makedirs(keep, exist_ok=True)
                open(os.path.join(keep, "page-%d.png" % w), "wb").write(seen["page_png"])
    finally:
        VIEW_W = saved


def check_print(br, html, short=False):
    """The page as printed: a print style sheet with an A4 page, and the
    verdict with its correction on page 1 at the A4 page's width (short: a
    run that stopped short, its reason and next step there instead)."""
    global VIEW_W, VIEW_H
    saved = VIEW_W, VIEW_H
    try:
        VIEW_W, VIEW_H = A4_W, A4_H
        target = br.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        sess = br.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        br.call("Page.enable", session=sess)
        br.call("Emulation.setDeviceMetricsOverride",
                {"width": A4_W, "height": A4_H, "deviceScaleFactor": 1, "mobile": False}, sess)
        br.call("Emulation.setEmulatedMedia", {"media": "print"}, sess)
        br.call("Page.navigate", {"url": "file://" + os.path.abspath(html)}, sess)
        br.wait_event(sess, "Page.loadEventFired")
        p = br.evaluate(sess, PRINT_JS)
        pdf = br.call("Page.printToPDF", {"paperWidth": 210 / 25.4, "paperHeight": 297 / 25.4,
                                          "preferCSSPageSize": True}, sess)
        br.call("Target.closeTarget", {"targetId": target})
        br.take_events(sess)
    finally:
        VIEW_W, VIEW_H = saved
    check(p["print_media"] and p["n_print_rules"] >= 1 and any("a4" in x.lower() for x in p["page_size"]),
          "no print style sheet with an A4 page: %s" % p)
    v, c = p["verdict"], p["next" if short else "correction"]
    if short:
        check(p["reason"] and p["reason"]["bottom"] <= A4_H, "printed, the reason is not on page 1: %s" % p["reason"])
    check(v and c and v["bottom"] <= A4_H and c["bottom"] <= A4_H,
          "printed, the verdict (%s) and the correction (%s) are not on page 1 (%d px)" % (v, c, A4_H))
    check(p["header"] and p["header"]["bottom"] <= (v or {}).get("top", 0) + 1, "printed, the header: %s" % p["header"])
    check(p["doc_width"] <= p["view_width"], "printed page wider than A4: %d > %d" % (p["doc_width"], p["view_width"]))
    data = base64.b64decode(pdf.get("data", ""))
    check(data[:5] == b"%PDF-", "Page.printToPDF gave no PDF")
    print("print: verdict %s, correction ends at %s of %d px on page 1; PDF %d bytes"
          % (v, c and round(c["bottom"]), A4_H, len(data)))


def check_report(br, html, rep, keep):
    """Every assertion on one report.html (rep: its report.json or None)."""
    src = open(html, encoding="utf-8").read()
    bad = EXTERNAL.findall(src)
    check(not bad, "report.html is not self-contained / has script: %s" % bad[:5])

    seen = open_page(br, html, DOM_JS, full_page=True)
    check(seen["nav_error"] is None, "navigation failed: %s" % seen["nav_error"])
    check(not seen["errors"], "console errors or exceptions: %s" % seen["errors"])
    for w in seen["warnings"]:
        print("note: browser warning:", w)
    external = [u for u in seen["requests"] if u != seen["url"] and not u.startswith(("data:", "about:"))]
    check(not external, "requests besides the file itself: %s" % external)
    check(seen["url"] in seen["requests"], "the DevTools Network domain saw no request for the page (%s)"
          % seen["requests"])

    d = seen["dom"]
    check(d["title"] == "radalign report" and d["h1"] == "Radar alignment check", "title %r, h1 %r" % (d["title"], d["h1"]))
    check(d["scripts"] == 0, "%d scripts in the page" % d["scripts"])
    check(d["doc_width"] <= d["view_width"], "page wider than the window: %d > %d" % (d["doc_width"], d["view_width"]))
    want = rep["verdict"]["status"] if rep else None
    check(d["verdict"] in ("PASS", "FAIL", "INCONCLUSIVE") and (want is None or d["verdict"] == want),
          "verdict shown %r, report.json %r" % (d["verdict"], want))
    check(d["verdict_visible"] and d["verdict_size"] >= 24, "verdict not visible or small (%s px)" % d["verdict_size"])
    text = " ".join(d["paragraphs"])
    if rep:
        v = rep["verdict"]
        line = "Pitch %+.2f° ± %.2f°, roll %+.2f° ± %.2f°" % (v["pitch_deg"], v["pitch_sigma_deg"], v["roll_deg"],
                                                           v["roll_sigma_deg"])
        check(line in text, "pitch and roll with σ %r not in the page" % line)
        check(v["correction"] in text, "correction %r not in the page" % v["correction"])
        # the MAN baseline in the verdict's own block, a row beside the RCS method's
        rows_m = {r["method"]: r["cells"] for r in d["methods"]}
        check(d["verdict_in_block"], "the verdict is not inside the #verdict block")
        want_cells = ["%+.2f° ± %.2f°" % (v["pitch_deg"], v["pitch_sigma_deg"]),
                      "%+.2f° ± %.2f°" % (v["roll_deg"], v["roll_sigma_deg"]), v["status"]]
        got = rows_m.get("rcs")
        check(got and got[0].startswith("RCS method") and got[1:] == want_cells,
              "RCS row in the verdict's table %s, want %s" % (got, want_cells))
        # the MAN baseline: for comparison, greyed, pitch and roll without σ, no verdict word
        check("verdict_man_baseline" not in rep and rep.get("schema_version") == 3 and rep.get("result") == "verdict",
              "report.json still has verdict_man_baseline, or schema_version %s, result %s"
              % (rep.get("schema_version"), rep.get("result")))
        bm = rep.get("baseline_man")
        got = rows_m.get("man")
        if bm:
            check("status" not in bm and set(bm) >= {"pitch_deg", "roll_deg"}, "baseline_man in report.json: %s" % bm)
            check(got and got[0].startswith("MAN baseline") and got[1] == "%+.2f°" % bm["pitch_deg"]
                  and got[2] == "%+.2f°" % bm["roll_deg"] and "no σ" in got[3]
                  and not any(w in got[3].split() for w in ("PASS", "FAIL", "INCONCLUSIVE")),
                  "MAN row %s against baseline_man %s" % (got, bm))
            mr = d["man_row"]
            grey = rgb_of(mr["colour"]) if mr else None
            check(mr and "baseline" in mr["cls"] and grey and max(grey) - min(grey) < 10 and 100 < grey[0] < 200,
                  "the MAN row is not greyed: %s" % mr)
        # the header: each field as report.json has it, above the verdict
        h, hd = rep.get("header") or {}, d["header"]
        for key, field in (("time-utc", "time_utc"), ("time-local", "time_local"), ("vehicle", "vehicle"),
                           ("operator", "operator"), ("radar-part", "radar_part"), ("radar-serial", "radar_serial"),
                           ("config-sha256", "config_sha256")):
            want_v = h.get(field) or "–"
            check(hd.get(key) == want_v, "header %s: page %r, report.json %r" % (key, hd.get(key), want_v))
        check(run_id_ok(src, hd, rep), "run id: page %r, meta %r, report.json %r"
              % (hd.get("run-id"), meta_run_id(src), rep.get("run_id")))
        check(h.get("software_version") and hd.get("software") == "radalign " + h["software_version"],
              "header software: %r / %r" % (hd.get("software"), h.get("software_version")))
        check(re.fullmatch(r"[0-9a-f]{64}", h.get("config_sha256") or ""), "config_sha256 %r" % h.get("config_sha256"))
        check(re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", h.get("time_utc") or ""), "time_utc %r" % h.get("time_utc"))
        check(d["header_top"] is not None and d["verdict_top"] is not None and d["header_top"] < d["verdict_top"],
              "the header is not above the verdict (%s, %s)" % (d["header_top"], d["verdict_top"]))
        idn = rep["identifiability"]
        f = d["fim"]
        check(f and f["visible"], "no visible #fim box")
        if f:
            check(f["rank"] == str(idn["rank"]) and f["cond"] == "%.3g" % idn["condition_number"]
                  and idn["verdict"] in f["text"] and idn["message"] in f["text"],
                  "FIM box %r against report.json %s" % (f["text"], idn))
            want_poor = [p["parameter"].replace("theta_", "θ") for p in idn.get("poorly_observed", [])]
            check(f["poor"] == want_poor, "FIM box names %s poorly observed, report.json %s" % (f["poor"], want_poor))
            # near the top: above the calibration table, within the first screen
            check(d["calib_top"] is not None and f["top"] < d["calib_top"] and f["top"] < VIEW_H,
                  "FIM box at %s px, calibration table at %s" % (f["top"], d["calib_top"]))
        b = rep["bootstrap"]
        check(b["used"] + b.get("failed", 0) + b.get("rejected", 0) == b["runs"]
              and len(b.get("rejected_runs", [])) == b.get("rejected"), "bootstrap counts: %s" % b)
    else:
        check(re.search(r"Pitch [+-]\d+\.\d\d° ± \d+\.\d\d°, roll [+-]\d+\.\d\d° ± \d+\.\d\d°", text),
              "pitch and roll with σ not in the page")
        check(any(r["method"] == "man" for r in d["methods"]), "MAN baseline not in the verdict's table")
        check(d["fim"] and d["fim"]["visible"] and "Identifiability:" in d["fim"]["text"], "no identifiability box")
    check(any(h.startswith("Calibration") for h in d["h2"]) and "Figures" in d["h2"], "sections: %s" % d["h2"])
    rows = d["rows"]
    check(len(rows) == 7 and all(len(r) == 7 for r in rows) and rows[0][1:] == [
        "step 1", "σ (CRLB)", "step 2", "σ (CRLB)", "final", rows[0][6]] and rows[0][6].startswith("σ (")
          and [r[0] for r in rows[1:]] == ["p_x [m]", "p_y [m]", "p_z [m]", "θz [°]", "θy [°]", "θx [°]"],
          "calibration table: %s" % rows[:2])
    if rep and len(rows) == 7:
        fin = rep["calibration"]["final"]
        ok = all(abs(float(rows[1 + k][5]) - fin[n]["value"]) < 1e-3 and abs(float(rows[1 + k][6]) - fin[n]["sigma"]) < 1e-3
                 for k, n in enumerate(["p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x"]))
        check(ok, "final calibration in the table differs from report.json")

    svgs = d["svgs"]
    titles = [s["title"] for s in svgs]
    check(len(svgs) == len(FIGURES) and all(t and t.startswith(f) for t, f in zip(titles, FIGURES)),
          "figures: %s" % titles)
    by = {f: s for f in FIGURES for s in svgs if (s["title"] or "").startswith(f)}
    ncorr = rep["correspondences"] if rep else None
    if "Reprojection error" in by:
        s = by["Reprojection error"]
        check(s["rects"] > 3 and [l[0] for l in s["legends"]] == ["step 1", "step 2", "2D baseline"],
              "reprojection histogram: %d bars, legend %s" % (s["rects"], s["legends"]))
    if "RCS against elevation" in by:
        s = by["RCS against elevation"]
        check(s["circles"] > 0 and (ncorr is None or s["circles"] == 2 * ncorr) and len(s["polylines"]) == 2
              and min(s["polylines"]) >= 10, "RCS plot: %d points (%s correspondences), curves %s"
              % (s["circles"], ncorr, s["polylines"]))
    if "Target positions" in by:
        s = by["Target positions"]
        check(s["circles"] > 0 and (ncorr is None or s["circles"] == ncorr), "target positions: %d points" % s["circles"])
    for f in BOOT_FIGURES:
        if f in by:
            check(by[f]["rects"] > 3, "%s: %d bars" % (f, by[f]["rects"]))
    if "Drive: the ground normal" in by:
        s = by["Drive: the ground normal"]
        check(s["circles"] > 20 and s["rects"] >= 2 and [l[0] for l in s["legends"]][:2] == ["pitch", "roll"],
              "drive figure: %d points, %d rects (the window), legend %s" % (s["circles"], s["rects"], s["legends"]))
    # every axis at 1-2-5 numbers
    for s in svgs:
        for axis in ("xticks", "yticks"):
            why = nice_ticks(s[axis])
            check(why is None, "%s, %s: %s" % (s["title"], axis, why))
    for s in svgs:
        check(not s["clipped_text"], "text outside its plot %r: %s" % (s["title"], s["clipped_text"]))
    if rep and rep["bootstrap"].get("rejected"):
        # a rejected run is degrees away: the histograms are drawn without it and count it at an edge
        n_beyond = max(sum(c for _, c in by[f]["beyond"]) for f in BOOT_FIGURES if f in by)
        check(n_beyond >= 1, "%d bootstrap runs rejected, none counted beyond a histogram's range"
              % rep["bootstrap"]["rejected"])
    layout_ok(svgs, d, VIEW_W)

    # the viewport screenshot
    try:
        img = png_decode(seen["viewport_png"])
    except ValueError as e:
        img = None
        check(False, "viewport screenshot: %s" % e)
    if img:
        check(img[:2] == (VIEW_W, VIEW_H), "viewport screenshot is %dx%d, want %dx%d" % (img[0], img[1], VIEW_W, VIEW_H))
        n, ncol, share = paint_stats(img)
        check(ncol > 50 and share > 0.02, "viewport screenshot looks blank: %d colours, %.1f%% not white"
              % (ncol, 100 * share))
        vc = rgb_of(d["verdict_colour"])
        k = count_colour(img, vc) if vc else 0
        check(k > 200, "the verdict's colour %s: %d pixels" % (d["verdict_colour"], k))
        print("viewport: %dx%d, %d colours, %.1f%% not white, %d pixels in the verdict's colour %s"
              % (img[0], img[1], ncol, 100 * share, k, d["verdict_colour"]))
    # the whole page: every figure painted
    try:
        page = png_decode(seen["page_png"])
    except ValueError as e:
        page = None
        check(False, "full-page screenshot: %s" % e)
    if page:
        check(page[:2] == seen["page_size"], "full-page screenshot %dx%d, page %dx%d" % (page[:2] + seen["page_size"]))
        blank = []
        for s in svgs:
            n, ncol, share = paint_stats(page, s["box"])
            if n < 10000 or ncol < 8 or share < 0.01:
                blank.append("%s (%d px, %d colours, %.1f%%)" % (s["title"], n, ncol, 100 * share))
        check(not blank, "figures not painted: %s" % blank)
        print("page: %dx%d, %d figures" % (page[0], page[1], len(svgs)))
    if keep:
        os.makedirs(keep, exist_ok=True)
        open(os.path.join(keep, "viewport.png"), "wb").write(seen["viewport_png"])
        open(os.path.join(keep, "page.png"), "wb").write(seen["page_png"])
    return seen


def meta_run_id(src):
    m = re.search(r"<meta name='radalign-run-id' content='([0-9a-f]*)'>", src)
    return m.group(1) if m else None


def run_id_ok(src, header, rep):
    """The page's run id (its meta element and its header) is report.json's: one run's set."""
    rid = rep.get("run_id") or ""
    return bool(re.fullmatch(r"[0-9a-f]{32}", rid)) and meta_run_id(src) == rid and header.get("run-id") == rid


SHORT_JS = r"""
(() => {
  const vis = e => { if (!e) return false; const r = e.getBoundingClientRect(); const s = getComputedStyle(e);
    return r.width > 0 && r.height > 0 && s.visibility !== 'hidden' && s.display !== 'none'; };
  const text = e => e ? e.textContent.replace(/\s+/g, ' ').trim() : null;
  const top = e => e ? e.getBoundingClientRect().top + scrollY : null;
  const v = document.querySelector('.v'), vb = document.querySelector('#verdict');
  return {verdict: text(v), verdict_visible: vis(v), verdict_size: v ? parseFloat(getComputedStyle(v).fontSize) : 0,
          in_block: !!(vb && v && vb.contains(v)), reason_attr: vb ? vb.dataset.reason : null,
          reason: text(document.querySelector('#verdict #reason')), next: text(document.querySelector('#verdict #next')),
          reason_visible: vis(document.querySelector('#reason')), reason_top: top(document.querySelector('#reason')),
          header: Object.fromEntries([...document.querySelectorAll('#header > div[id^=hdr-]')].map(e =>
            [e.id.slice(4), text(e.querySelector('.val'))])),
          header_top: top(document.querySelector('#header')), verdict_top: top(vb),
          seen: [...document.querySelectorAll('table#seen tr')].map(r => [...r.cells].map(text)),
          svgs: document.querySelectorAll('svg').length, body: document.body.innerText};
})()
"""


def check_short_report(br, build, tmp):
    """A run that stops short (its CAN log cut to 40 lines, its capture to
    2 s: too few poses) into the --out of the report above: its report.html
    shows the reason where the verdict would be, on page 1, with what was
    seen, and nothing of the earlier run's verdict. (With too few poses check
    registers the session again from 8 starts, a pass over the capture each:
    over the whole capture that was most of this test's time.)"""
    first = json.load(open(tmp + "/out/report.json"))
    with open(tmp + "/session/radar.log") as f, open(tmp + "/short.log", "w") as g:
        g.writelines(l for _, l in zip(range(40), f))
    cut_pcap.cut(tmp + "/session/lidar.pcap", tmp + "/short.pcap", 2)
    r = subprocess.run([build + "/radalign", "check", "--quiet", "--config", tmp + "/radalign.json",
                        "--can", tmp + "/short.log", "--lidar", tmp + "/short.pcap",
                        "--out", tmp + "/out", "--bootstrap", "0"], capture_output=True, text=True, timeout=300)
    html = tmp + "/out/report.html"
    rep = json.load(open(tmp + "/out/report.json")) if os.path.exists(tmp + "/out/report.json") else {}
    check(r.returncode != 0 and rep.get("result") == "none" and rep.get("reason") == "too_few_poses"
          and "verdict" not in rep and rep.get("run_id") != first.get("run_id"),
          "short check: exit %d, report.json %s" % (r.returncode, {k: rep.get(k) for k in ("result", "reason", "run_id")}))
    if not rep:
        return
    src = open(html, encoding="utf-8").read()
    check(not EXTERNAL.findall(src), "short report.html is not self-contained")
    seen = open_page(br, html, SHORT_JS)
    check(not seen["errors"] and seen["nav_error"] is None, "short report: errors %s" % seen["errors"])
    d = seen["dom"]
    check(d["verdict"] == "NO RESULT" and d["verdict_visible"] and d["verdict_size"] >= 24 and d["in_block"]
          and d["reason_attr"] == rep["reason"], "short report's verdict box: %r, %s px, reason %r"
          % (d["verdict"], d["verdict_size"], d["reason_attr"]))
    check(d["reason"] and rep["message"] in d["reason"] and d["reason_visible"] and d["reason_top"] < VIEW_H,
          "the reason %r not shown in the first screen (%r at %s px)" % (rep["message"], d["reason"], d["reason_top"]))
    check(d["next"] and rep["next_step"] in d["next"], "the next step %r not shown: %r" % (rep["next_step"], d["next"]))
    check(not any(w in d["body"].split() for w in ("PASS", "FAIL", "INCONCLUSIVE")) and d["svgs"] == 0,
          "a short report with a verdict's word or %d figures" % d["svgs"])
    check(run_id_ok(src, d["header"], rep) and d["header_top"] < d["verdict_top"],
          "short report's header: run id %r / %r" % (d["header"].get("run-id"), rep.get("run_id")))
    sn = rep["seen"]
    rows = {r[0]: r[1] for r in d["seen"] if len(r) == 2}
    check(rows.get("target poses registered") == str(sn["target_poses"])
          and rows.get("radar cycles") == str(sn["radar_cycles"])
          and rows.get("drive revolutions") == str(sn["drive_revolutions"]),
          "what the run saw: page %s, report.json %s" % (rows, sn))
    check_print(br, html, short=True)
    print("short report: %s: %s" % (d["verdict"], d["reason"]))


def controls(br, html, tmp):
    """Broken copies of the report: each detector must fire."""
    src = open(html, encoding="utf-8").read()

    def variant(name, extra):
        p = os.path.join(tmp, name + ".html")
        open(p, "w", encoding="utf-8").write(src.replace("</body>", extra + "</body>", 1))
        return open_page(br, p)

    def caught(name, found, what):
        check(found, "control %s: %s was not detected" % (name, what))
        print("control %s: %s" % (name, ("caught: %s" % found[0]) if found else "NOT caught"))

    s = variant("console", "<script>console.error('injected by the test')</script>")
    caught("console", [e for e in s["errors"] if "console.error" in e and "injected by the test" in e],
           "an injected console.error")
    s = variant("throw", "<script>radalign_no_such_function();</script>")
    caught("throw", [e for e in s["errors"] if "exception" in e and "radalign_no_such_function" in e],
           "a throwing script")
    s = variant("syntax", "<script>let = = ;</script>")
    caught("syntax", [e for e in s["errors"] if "exception" in e and "SyntaxError" in e], "a broken script")
    s = variant("svg-nan", "<svg width='20' height='20'><circle cx='nan' cy='5' r='2'/></svg>")
    caught("svg-nan", [e for e in s["errors"] if "cx" in e and "nan" in e], "a NaN in an SVG attribute (no script)")
    s = variant("external", "<img src='http://radalign.invalid/x.png'>")
    caught("external", [u for u in s["requests"] if u == "http://radalign.invalid/x.png"], "an external image")
    caught("external-static", EXTERNAL.findall(open(os.path.join(tmp, "external.html")).read()),
           "an external image (in the HTML)")
    s = variant("overlap", "<style>.figs figure{margin-top:-150px}</style>")
    s = open_page(br, os.path.join(tmp, "overlap.html"), DOM_JS)
    caught("overlap", layout_problems(s["dom"]["svgs"], s["dom"]), "figures drawn over each other")
    s = variant("blank", "<style>body{visibility:hidden}</style>")
    n, ncol, share = paint_stats(png_decode(s["viewport_png"]))
    caught("blank", ["%d colours, %.1f%% not white" % (ncol, 100 * share)] if ncol <= 50 or share <= 0.02 else [],
           "a page that paints nothing")
    check(not s["errors"], "the blank page had errors: %s" % s["errors"])


def make_report(build, tmp):
    here = os.path.dirname(os.path.abspath(__file__))
    top = os.path.dirname(os.path.dirname(here))
    scen = json.load(open(os.path.join(top, "tests/data/scenarios/workshop.json")))
    scen["session"].update({"heights": 8, "positions_per_height": 2, "height_min_m": 0.3, "height_max_m": 1.4})
    scen["drive"]["duration_s"] = 12  # a drive: daemon.min_drive_s (10 s) of motion
    scen["radar"]["mount"]["pitch_deg"] = 4.8
    scen["radar"]["mount"]["roll_deg"] = -0.8
    sp = os.path.join(tmp, "scenario.json")
    json.dump(scen, open(sp, "w"))
    r = subprocess.run([build + "/radalign", "simulate", "--quiet", "--scenario", sp, "--out", tmp + "/session"],
                       capture_output=True, text=True, timeout=300)
    check(r.returncode == 0, "simulate: exit %d %s" % (r.returncode, r.stderr))
    cfg = json.load(open(os.path.join(top, "systemd/radalign.json")))
    cfg["vehicle"] = {"vin": "WVWZZZ1JZXW000001", "radar_part": "SRR208 <test> & part", "radar_serial": "SN 0042"}
    cp = os.path.join(tmp, "radalign.json")
    json.dump(cfg, open(cp, "w"), indent=1)
    r = subprocess.run([build + "/radalign", "check", "--quiet", "--config", cp,
                        "--can", tmp + "/session/radar.log", "--lidar", tmp + "/session/lidar.pcap",
                        "--out", tmp + "/out", "--bootstrap", "80", "--operator", "J. Müller <workshop 3>"],
                       capture_output=True, text=True, timeout=300)
    check(r.returncode in (0, 1, 3) and os.path.exists(tmp + "/out/report.html"),
          "check: exit %d %s" % (r.returncode, r.stderr))
    # (not the terminal's verdict line: tests/run.sh greps a failed test's log for FAIL)
    print("report made in %.1f s (radalign check exit status %d)" % (time.monotonic() - T0, r.returncode))
    return tmp + "/out/report.html"


def main():
    sys.stdout.reconfigure(line_buffering=True)  # keep stdout and stderr in order in a log
    args = sys.argv[1:]
    if not args or args[0].startswith("-"):
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    build, html, keep = args[0], None, None
    i = 1
    while i < len(args):
        if args[i] in ("--html", "--keep") and i + 1 < len(args):
            if args[i] == "--html":
                html = args[i + 1]
            else:
                keep = args[i + 1]
            i += 2
        else:
            print("unknown argument %r" % args[i], file=sys.stderr)
            sys.exit(2)
    exe = os.environ.get("RADALIGN_CHROMIUM") or shutil.which("chromium")
    if not check(exe and os.access(exe, os.X_OK), "no chromium (Debian package chromium; make deps)"):
        done()
    with tempfile.TemporaryDirectory() as tmp:
        report_made = html is None
        if report_made:
            html = make_report(build, tmp)
            if TALLY.failed:
                done()
        rj = os.path.join(os.path.dirname(os.path.abspath(html)), "report.json")
        rep = json.load(open(rj)) if os.path.exists(rj) else None
        t1 = time.monotonic()
        br = Browser(exe, os.path.join(tmp, "profile"), os.path.join(tmp, "chromium.log"))
        try:
            print("browser: %s" % br.version.get("product"))
            check_report(br, html, rep, keep)
            check_print(br, html)
            check_layout(br, html, keep)
            if report_made:
                controls(br, html, tmp)
                check_short_report(br, build, tmp)
        except (TimeoutError, EOFError, RuntimeError, OSError) as e:
            check(False, "DevTools: %s: %s" % (type(e).__name__, e))
            sys.stderr.write(open(os.path.join(tmp, "chromium.log"), errors="replace").read()[-3000:])
        finally:
            br.close()
        print("browser part: %.1f s" % (time.monotonic() - t1))
    done()


if __name__ == "__main__":
    main()
