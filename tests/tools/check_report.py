#!/usr/bin/env python3
"""Checks the demo's HTML report: every figure is an inline SVG with drawing elements; every
table holds the numbers it should, consistent with each other (cells against their means,
counts within their totals); the main job's results are within the bounds it has reached
(BOUNDS: a regression fails here); and a headless Chromium screenshot of the page is a real
rendering (not blank). Usage: check_report.py REPORT_DIR SCREENSHOT.png"""
import re
import shutil
import struct
import subprocess
import sys
import zlib

EXPECTED_FIGURES = ["outlines", "heatmap", "weights-chess", "weights-teeth", "replacement", "reeb"]

# Upper bounds of the mean mismatches per run (total, function, style) of `demo --quick`, per
# sorting table, and lower bounds of the replacement hit rates: what the main job reaches today
# (docs/results.md) with a margin for its random scans. Tighten them when the method improves.
MISMATCH_BOUNDS = {"Table 7.3": (1.5, 0.5, 1.5), "Table 7.4": (1.5, 0.5, 1.5),
                   "Table 7.11": (13.0, 10.0, 7.5), "Table 7.12": (13.0, 10.0, 7.5)}  # weights from each run's training labels
HIT_RATE_BOUNDS = {"average": 0.65, "weighted": 0.65, "best": 0.40}
# The live session's groups (`demo --quick`: 16 of 16 chess pieces sorted right against 5 by
# their own labels; 8 of 8 of patient A's tooth types, the mirror crown first for 6M): lower
# bounds of the share right, and a decision within this many milliseconds of the last scan.
LIVE_BOUNDS = {"group_sort": 0.8, "group_replace": 0.6}
LIVE_DECISION_MS = 100.0


def fail(message):
    print("check_report: " + message, file=sys.stderr)
    sys.exit(1)


def decode_png(data):
    """(width, height, rows of RGB tuples) of an 8-bit RGB or RGBA PNG."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail("screenshot is not a PNG")
    pos, chunks, idat = 8, {}, b""
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IDAT":
            idat += body
        else:
            chunks.setdefault(kind, body)
        pos += 12 + length
    width, height, depth, colour = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
    if depth != 8 or colour not in (2, 6):
        fail("unexpected PNG format (depth %d, colour type %d)" % (depth, colour))
    bpp = 3 if colour == 2 else 4
    raw, stride, rows, prev = zlib.decompress(idat), width * bpp, [], bytearray(width * bpp)
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b, c = prev[x], prev[x - bpp] if x >= bpp else 0
            if kind == 1:
                line[x] = (line[x] + a) & 255
            elif kind == 2:
                line[x] = (line[x] + b) & 255
            elif kind == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return width, height, bpp, rows


def section(html, heading):
    """The HTML from the <h2> containing `heading` to the next <h2>."""
    m = re.search(r"<h2>[^<]*%s[^<]*</h2>(.*?)(?=<h2>|</body>)" % re.escape(heading), html, re.S)
    if not m:
        fail("the report lacks " + heading)
    return m.group(1)


def check_mismatch_table(name, body):
    """A sorting table: one row per training style, one a/b/c cell (total/function/style
    mismatches) per training function, and their means below."""
    rows = re.findall(r"<tr><th>[^<]+</th>((?:<td[^>]*>[^<]*</td>)+)</tr>", body)
    cells = [re.findall(r"<td[^>]*>([^<]*)</td>", r) for r in rows]
    if len(cells) < 2 or any(len(r) != 5 for r in cells):
        fail("%s: expected a row of 5 cells per training set, got %s" % (name, [len(r) for r in cells]))
    triples = []
    for text in (c for r in cells for c in r):
        m = re.fullmatch(r"(\d+)/(\d+)/(\d+)", text)
        if not m:
            fail("%s: cell '%s' is not total/function/style" % (name, text))
        total, function, style = map(int, m.groups())
        # A piece is mismatched when its function or its style is wrong (or both).
        if not (max(function, style) <= total <= function + style):
            fail("%s: cell %s is inconsistent" % (name, text))
        triples.append((total, function, style))
    m = re.search(r"mean mismatches per run: <b>([0-9.]+) total / ([0-9.]+) function / ([0-9.]+) style</b>", body)
    if not m:
        fail("%s: the mean mismatches are missing" % name)
    means = tuple(float(x) for x in m.groups())
    for k, label in enumerate(["total", "function", "style"]):
        computed = sum(t[k] for t in triples) / len(triples)
        if abs(computed - means[k]) > 0.051:
            fail("%s: mean %s %.1f does not match its cells (%.2f)" % (name, label, means[k], computed))
        if means[k] > MISMATCH_BOUNDS[name][k]:
            fail("%s: mean %s mismatches %.1f above the bound %.1f" % (name, label, means[k], MISMATCH_BOUNDS[name][k]))
    return means


def check_tables(html):
    for name in MISMATCH_BOUNDS:
        check_mismatch_table(name, section(html, "(%s)" % name))
    tcf = section(html, "(Table 7.10)")
    m = re.search(r"consistency-weighted ([0-9]+\.?[0-9]*), equal weights ([0-9]+\.?[0-9]*)", tcf)
    if not m:
        fail("Table 7.10: the TCF of the learned and of equal weights is missing")
    learned, equal = float(m.group(1)), float(m.group(2))
    # Consistency learning (eq. 7.5) weights each metric by its own TCF; it does not minimize
    # the TCF of the sum, so it need not beat equal weights exactly. It must stay within 10 % of
    # them: 201.5 vs 189.7 here since small patches are measured where the mesh resolves them
    # (equal weights were 271.3 while facet-reading metrics counted as much as the others);
    # 155.8 vs 165.7 on the full data (`experiment teeth`, docs/results.md).
    if not (0 < learned <= 1.1 * equal):
        fail("Table 7.10: learned weights give TCF %.2f, more than 10 %% above equal weights' %.2f" % (learned, equal))
    subsets = re.findall(r"<tr><td>([A-Fa-f]+)</td><td>([0-9.]+)</td></tr>", tcf)
    if len(subsets) < 5 or any(float(v) <= 0 for _, v in subsets):
        fail("Table 7.10: expected positive TCF values for at least 5 training subsets, got %s" % subsets)
    hits = dict((k, (int(a), int(b))) for k, a, b in
                re.findall(r"<tr><td>([a-z]+)</td><td>(\d+) / (\d+)</td></tr>", section(html, "Replacing a missing tooth")))
    for strategy, bound in HIT_RATE_BOUNDS.items():
        if strategy not in hits:
            fail("replacement: no hit count for strategy '%s'" % strategy)
        got, queries = hits[strategy]
        if queries == 0 or got > queries or got < bound * queries:
            fail("replacement: %s strategy %d / %d hits, bound %.0f %%" % (strategy, got, queries, 100 * bound))


def check_live(html):
    """The live session: one sorted group and one patient, each decided right often enough and
    soon enough, the sort never worse than the scans' own labels, one table row per scan."""
    body = section(html, "Live session")
    groups = re.findall(r"<p>(group_sort|group_replace), ([0-9.]+) ms after the group's last scan result: (\d+) of (\d+) right "
                        r"\(each scan alone: (\d+)\)\.</p><table class=\"live\">(.*?)</table>", body, re.S)
    if sorted(g[0] for g in groups) != ["group_replace", "group_sort"]:
        fail("live session: expected one group_sort and one group_replace group, got %s" % [g[0] for g in groups])
    for kind, ms, right, total, alone, table in groups:
        right, total, alone = int(right), int(total), int(alone)
        rows = len(re.findall(r"<tr><td>\d+</td>", table))
        if rows != total or total == 0:
            fail("live session: %s lists %d scans for %d" % (kind, rows, total))
        if right < LIVE_BOUNDS[kind] * total or right > total:
            fail("live session: %s %d of %d right, bound %.0f %%" % (kind, right, total, 100 * LIVE_BOUNDS[kind]))
        if kind == "group_sort" and right < alone:
            fail("live session: the group sort (%d right) lost to the scans' own labels (%d)" % (right, alone))
        if float(ms) > LIVE_DECISION_MS:
            fail("live session: %s came %s ms after the last scan result (bound %.0f)" % (kind, ms, LIVE_DECISION_MS))
    if not re.search(r"Missing 6M \(weighted\): 1\. a_6M\.glb", body):
        fail("live session: the mirror crown a_6M.glb is not the first donor for patient A's 6M")


def check_figures(html, figures):
    """Fails unless every figure id is an inline <svg class="figure"> with at least five drawing elements."""
    for figure in figures:
        m = re.search(r'<svg class="figure" id="%s"[^>]*>(.*?)</svg>' % re.escape(figure), html, re.S)
        if not m:
            fail("figure '%s' is missing" % figure)
        shapes = len(re.findall(r"<(polygon|rect|polyline|path|circle)\b", m.group(1)))
        if shapes < 5:
            fail("figure '%s' has %d drawing elements" % (figure, shapes))


def screenshot_check(report_dir, screenshot):
    """Renders REPORT_DIR/index.html in headless Chromium to SCREENSHOT and fails when it looks
    blank; returns (width, height, colours, inked %)."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if not browser:
        fail("chromium is not installed (tools/bootstrap.sh installs it)")
    subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--window-size=1200,4000",
                    "--screenshot=" + screenshot, "file://" + report_dir + "/index.html"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
    width, height, bpp, rows = decode_png(open(screenshot, "rb").read())
    if (width, height) != (1200, 4000):
        fail("screenshot is %dx%d" % (width, height))
    colours, inked = set(), 0
    for y in range(0, height, 4):
        row = rows[y]
        for x in range(0, width * bpp, bpp * 4):
            px = row[x:x + 3]
            colours.add(px)
            inked += px != b"\xff\xff\xff"
    samples = (height // 4) * (width // 4)
    if len(colours) < 50 or inked < 0.03 * samples:
        fail("screenshot looks blank: %d colours, %.1f %% inked" % (len(colours), 100.0 * inked / samples))
    return width, height, len(colours), 100.0 * inked / samples


def main():
    report_dir, screenshot = sys.argv[1], sys.argv[2]
    html = open(report_dir + "/index.html", encoding="utf-8").read()
    check_live(html)
    check_figures(html, EXPECTED_FIGURES)
    check_tables(html)
    width, height, colours, inked = screenshot_check(report_dir, screenshot)
    print("report ok: %d figures, screenshot %dx%d, %d colours, %.1f %% inked" % (len(EXPECTED_FIGURES), width, height, colours, inked))


if __name__ == "__main__":
    main()
