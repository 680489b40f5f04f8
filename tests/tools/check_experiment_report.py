#!/usr/bin/env python3
"""Checks the report of `turnstyle experiment chess|teeth --data DIR --report OUT` (issue 37).
Chess: the outline grid (one outline per piece) and the distance heatmap are inline SVGs; each
function confusion matrix counts every unknown of every run once, and its off-diagonal sum is
the function mismatches of the mismatch table beside it. Teeth: the heatmap, weights and
replacement figures are there, and the new-patient confusion counts every crown once. Both: the
verdict table has a row per scan, and a headless Chromium screenshot is a real rendering.
Usage: check_experiment_report.py REPORT_DIR SCREENSHOT.png"""
import re
import sys

from check_report import check_figures, fail, screenshot_check, section


def numbers(cells):
    return [int(c) for c in cells]


def check_step(html, step, styles, functions):
    matrix = confusion_matrix(section(html, "Function confusion, %s assignment" % step), step, functions)
    runs, unknowns = styles * functions, (styles - 1) * (functions - 1)
    total = sum(map(sum, matrix))
    if total != runs * unknowns:
        fail("%s confusion: %d entries for %d runs of %d unknowns" % (step, total, runs, unknowns))
    wrong = total - sum(matrix[i][i] for i in range(functions))
    table = section(html, "Mismatches per run, %s assignment" % step)
    cells = re.findall(r"<td[^>]*>(\d+)/(\d+)/(\d+)</td>", table)
    if len(cells) != runs:
        fail("%s mismatch table: %d cells for %d runs" % (step, len(cells), runs))
    function_wrong = sum(int(c[1]) for c in cells)
    if function_wrong != wrong:
        fail("%s: the confusion's %d wrong functions are not the table's %d" % (step, wrong, function_wrong))
    return 1.0 - wrong / total


def confusion_matrix(body, name, functions):
    rows = re.findall(r"<tr><th>[^<]+</th>((?:<td[^>]*>[^<]*</td>)+)</tr>", body)
    if len(rows) != functions:
        fail("%s confusion: %d rows for %d functions" % (name, len(rows), functions))
    matrix = [numbers(re.findall(r"<td[^>]*>(\d+)</td>", r)) for r in rows]
    if any(len(r) != functions for r in matrix):
        fail("%s confusion: a row without one count per function" % name)
    return matrix


def verdict_rows(html, scans):
    rows = re.findall(r"<tr><td>[^<]*</td><td>[^<]*</td><td>[^<]*</td><td[^>]*>(trusted|doubtful)</td><td[^>]*>(trusted|doubtful)</td>",
                      section(html, "Verdicts per scan"))
    if len(rows) != scans:
        fail("the verdict table has %d rows for %d scans" % (len(rows), scans))
    return rows


def check_chess(html):
    m = re.search(r"<p>(\d+) pieces, (\d+) sets × (\d+) functions", html)
    if not m:
        fail("the report does not say how many pieces, sets and functions it holds")
    pieces, styles, functions = map(int, m.groups())
    if pieces != styles * functions:
        fail("%d pieces are not %d sets × %d functions" % (pieces, styles, functions))
    check_figures(html, ["outlines", "heatmap"])
    outlines = re.search(r'<svg class="figure" id="outlines"[^>]*>(.*?)</svg>', html, re.S).group(1)
    if outlines.count("<polygon") != pieces:
        fail("the outline grid draws %d outlines for %d pieces" % (outlines.count("<polygon"), pieces))
    heatmap = re.search(r'<svg class="figure" id="heatmap"[^>]*>(.*?)</svg>', html, re.S).group(1)
    if heatmap.count("<rect") != pieces * pieces:
        fail("the heatmap has %d cells for %d pieces" % (heatmap.count("<rect"), pieces))
    right = {step: check_step(html, step, styles, functions) for step in ("single-step", "multi-step")}
    rows = verdict_rows(html, pieces)
    return "%d pieces, functions right %.0f %% single-step / %.0f %% multi-step, %d of %d outlines trusted" % (
        pieces, 100 * right["single-step"], 100 * right["multi-step"], sum(r[0] == "trusted" for r in rows), pieces)


def check_teeth(html):
    m = re.search(r"<p>(\d+) crowns, (\d+) styles × (\d+) tooth types", html)
    if not m:
        fail("the report does not say how many crowns, styles and tooth types it holds")
    crowns, styles, functions = map(int, m.groups())
    check_figures(html, ["heatmap", "weights-teeth", "replacement"])
    matrix = confusion_matrix(section(html, "Tooth-type confusion, each style a new patient"), "new patient", functions)
    if sum(map(sum, matrix)) != crowns:
        fail("new patient confusion: %d entries for %d crowns" % (sum(map(sum, matrix)), crowns))
    right = sum(matrix[i][i] for i in range(functions))
    rows = verdict_rows(html, crowns)
    return "%d crowns of %d styles, tooth types right as a new patient %d of %d, %d of %d descriptors trusted" % (
        crowns, styles, right, crowns, sum(r[1] == "trusted" for r in rows), crowns)


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    report_dir, screenshot = sys.argv[1], sys.argv[2]
    html = open(report_dir + "/index.html", encoding="utf-8").read()
    if "<h1>Chess sorting on " in html:
        summary = check_chess(html)
    elif "<h1>Teeth on " in html:
        summary = check_teeth(html)
    else:
        fail("neither a chess nor a teeth experiment report")
    width, height, colours, inked = screenshot_check(report_dir, screenshot)
    print("experiment report ok: %s; screenshot %dx%d, %d colours, %.1f %% inked" % (summary, width, height, colours, inked))

if __name__ == "__main__":
    main()
