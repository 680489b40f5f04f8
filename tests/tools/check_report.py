#!/usr/bin/env python3
"""Checks the demo's HTML report: every figure is an inline SVG with drawing elements, and a
headless Chromium screenshot of the page is a real rendering (not blank). Usage:
check_report.py REPORT_DIR SCREENSHOT.png"""
import re
import shutil
import struct
import subprocess
import sys
import zlib

EXPECTED_FIGURES = ["outlines", "heatmap", "weights-chess", "weights-teeth", "replacement", "reeb"]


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


def main():
    report_dir, screenshot = sys.argv[1], sys.argv[2]
    html = open(report_dir + "/index.html", encoding="utf-8").read()
    for figure in EXPECTED_FIGURES:
        m = re.search(r'<svg class="figure" id="%s"[^>]*>(.*?)</svg>' % re.escape(figure), html, re.S)
        if not m:
            fail("figure '%s' is missing" % figure)
        shapes = len(re.findall(r"<(polygon|rect|polyline|path|circle)\b", m.group(1)))
        if shapes < 5:
            fail("figure '%s' has %d drawing elements" % (figure, shapes))
    for table in ["Table 7.3", "Table 7.4", "Table 7.11", "Table 7.12", "Table 7.10"]:
        if table not in html:
            fail("the report lacks " + table)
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
    print("report ok: %d figures, screenshot %dx%d, %d colours, %.1f %% inked" % (len(EXPECTED_FIGURES), width, height, len(colours),
                                                                                  100.0 * inked / samples))


main()
