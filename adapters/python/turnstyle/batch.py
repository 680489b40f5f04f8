"""Feature extraction of many inputs on a Dask cluster, into a shape library (issue 22).

    python3 -m turnstyle.batch MANIFEST... --library DB [--scheduler ADDRESS | --local N]
        [--descriptors outline|3d|all|spectral] [--spectral] [--retries N] [--window N] [--quiet] [--json]

Each task reads its own input file and returns its SHA-256 and feature blob
(turnstyle.file_features, what `turnstyle library add` computes); the driver — this process —
writes them to the library in input order, in transactions, so that the library is the one
`turnstyle library add` makes of the same inputs (same ids, sources, hashes, labels and
feature bytes). Inputs stored already (same bytes and options) are skipped before any task is
sent, so a run that was stopped resumes where it stopped. A failing task is retried up to
--retries times (on any worker); an input that keeps failing is reported and the others go on
(exit code 1). A worker that dies takes no stored result with it: results are stored by the
driver, and Dask runs the lost tasks again elsewhere.

Without --scheduler a LocalCluster of --local N worker processes (one thread each; default:
the machine's cores) is started. With --scheduler ADDRESS the workers of that cluster must be
able to import turnstyle and read the input paths (shared storage). Journals are read by
`turnstyle library add` only.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import turnstyle


@dataclass
class Input:
    """One input: a manifest row."""
    source: str  # what the library records (absolute path)
    file: str
    style: str
    function: str


@dataclass
class BatchResult:
    """What a run did: counts and the inputs that kept failing (source, error)."""
    inputs: int = 0
    added: int = 0
    skipped: int = 0
    failed: list = field(default_factory=list)
    seconds: float = 0.0
    workers: int = 0

    def to_json(self, library: str, options: str) -> dict:
        return {"version": 1, "library": library, "inputs": self.inputs, "added": self.added, "skipped": self.skipped,
                "failed": [{"source": s, "error": e} for s, e in self.failed], "options": options,
                "workers": self.workers, "seconds": self.seconds}


def inputs_of(manifests: list[str]) -> list[Input]:
    """Every row of the manifests, in order (what `library add` reads)."""
    out = []
    for m in manifests:
        if not m.endswith(".csv"):
            raise turnstyle.Error(f"{m}: turnstyle.batch reads manifests (.csv); add journals with `turnstyle library add`")
        for row in turnstyle.read_manifest(m):
            out.append(Input(row["source"], row["file"], row["style"], row["function"]))
    return out


def compute(file: str, descriptors: str, spectral: bool) -> dict:
    """The task: one input's SHA-256 and feature blob (runs on a worker)."""
    import turnstyle as ts  # on the worker
    return ts.file_features(file, descriptors=descriptors, spectral=spectral)


class Progress:
    """A progress bar on stderr, as the CLI draws it."""

    def __init__(self, total: int, quiet: bool):
        self.total, self.quiet, self.done, self.start = total, quiet, 0, time.monotonic()
        self.tty = sys.stderr.isatty()

    def tick(self, n: int = 1) -> None:
        self.done += n
        if not self.quiet and (self.tty or self.done == self.total):
            self._draw()

    def _draw(self) -> None:
        filled = 24 * self.done // self.total if self.total else 24
        elapsed = time.monotonic() - self.start
        eta = f"  eta {elapsed / self.done * (self.total - self.done):.0f} s" if 0 < self.done < self.total else f"  {elapsed:.1f} s"
        end = "\n" if self.done == self.total else ""
        sys.stderr.write(f"\rbatch [{'#' * filled}{' ' * (24 - filled)}] {self.done}/{self.total}{eta}{end}")
        sys.stderr.flush()


def run(client, inputs: list[Input], library: str, descriptors: str = "all", spectral: bool = False, retries: int = 2,
        window: int = 0, batch: int = 32, quiet: bool = True,
        progress: Optional[Callable[[int, int], None]] = None) -> BatchResult:
    """Computes the features of `inputs` on the Dask `client`'s workers into `library`.

    At most `window` inputs (default 8 per worker) are in flight or waiting to be stored, so the
    driver holds a bounded number of blobs; results are stored in input order, `batch` per
    transaction (and whatever is ready when a slow input holds the order up). `progress(done,
    total)` is called after each input is stored, skipped or given up.
    """
    from distributed import as_completed

    start = time.monotonic()
    result = BatchResult(inputs=len(inputs), workers=len(client.scheduler_info()["workers"]))
    window = window or max(8, 8 * result.workers)
    bar = Progress(len(inputs), quiet)

    def tick():
        bar.tick()
        if progress:
            progress(bar.done, bar.total)

    with turnstyle.Library(library, create=True) as lib:
        # The inputs stored already are skipped before any task: what makes a run resumable.
        # Hashing reads each file once on the driver (the tasks read it again).
        todo = []
        for i, inp in enumerate(inputs):
            try:
                sha = turnstyle.sha256_file(inp.file)
            except turnstyle.Error as e:
                result.failed.append((inp.source, str(e)))
                tick()
                continue
            if lib.contains(sha, descriptors, spectral):
                result.skipped += 1
                tick()
            else:
                todo.append((i, sha))

        pending = {}  # input index -> computed row, waiting for the inputs before it
        order = [i for i, _ in todo]
        expected = dict(todo)
        next_store = 0  # position in `order` of the next input to store
        stored_shas = set()  # this run's: the same file listed twice is stored once, as `library add` does

        def flush() -> None:
            nonlocal next_store
            rows = []
            while next_store < len(order) and order[next_store] in pending:
                row = pending.pop(order[next_store])
                next_store += 1
                if row is None:
                    continue  # failed: reported already
                if row["sha256"] in stored_shas:
                    result.skipped += 1
                    tick()
                    continue
                stored_shas.add(row["sha256"])
                rows.append(row)
                if len(rows) == batch:
                    store(rows)
                    rows = []
            if rows:
                store(rows)

        def store(rows: list) -> None:
            lib.add_all([{k: r[k] for k in ("source", "sha256", "features", "style", "function")} for r in rows])
            result.added += len(rows)
            for _ in rows:
                tick()

        submitted = 0
        futures = as_completed()
        index_of = {}

        def submit_more() -> None:
            nonlocal submitted
            while submitted < len(order) and submitted - next_store < window:
                i = order[submitted]
                f = client.submit(compute, inputs[i].file, descriptors, spectral, retries=retries, pure=False)
                index_of[f.key] = i
                futures.add(f)
                submitted += 1

        submit_more()
        for f in futures:
            i = index_of.pop(f.key)
            inp = inputs[i]
            try:
                r = f.result()
                if r["sha256"] != expected[i]:
                    raise turnstyle.Error(f"{inp.file} changed while the batch ran (its SHA-256 is not the one hashed first)")
                pending[i] = {"source": inp.source, "sha256": r["sha256"], "features": r["features"], "style": inp.style,
                              "function": inp.function}
            except Exception as e:  # the task's error after its retries, or its workers died
                result.failed.append((inp.source, str(e) or type(e).__name__))
                pending[i] = None
                tick()
            f.release()
            flush()
            submit_more()
        flush()
    result.seconds = time.monotonic() - start
    return result


def main(argv: Optional[list[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python3 -m turnstyle.batch", description=__doc__.split("\n\n")[0])
    p.add_argument("inputs", nargs="+", metavar="MANIFEST", help="manifests (.csv) whose files are added")
    p.add_argument("--library", required=True, metavar="DB", help="the SQLite library (created if missing)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://head:8786")
    where.add_argument("--local", type=int, metavar="N", help="a LocalCluster of N worker processes (default: every core)")
    p.add_argument("--descriptors", choices=("outline", "3d", "all", "spectral"), default="all")
    p.add_argument("--spectral", action="store_true")
    p.add_argument("--retries", type=int, default=2, help="retries of a failing task (default 2)")
    p.add_argument("--window", type=int, default=0, help="inputs in flight at most (default 8 per worker)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="the summary as JSON on stdout")
    args = p.parse_args(argv)
    if args.local is not None and args.local < 1:
        p.error("--local needs at least one worker")
    if args.retries < 0:
        p.error("--retries takes 0 or more")
    try:
        inputs = inputs_of(args.inputs)
    except turnstyle.Error as e:
        print(f"turnstyle.batch: {e}", file=sys.stderr)
        return 1
    from distributed import Client, LocalCluster

    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.local or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        client = Client(cluster)
    try:
        result = run(client, inputs, args.library, args.descriptors, args.spectral, args.retries, args.window, quiet=args.quiet)
    except turnstyle.Error as e:
        print(f"turnstyle.batch: {e}", file=sys.stderr)
        return 1
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    for source, error in result.failed:
        print(f"turnstyle.batch: {source}: {error}", file=sys.stderr)
    if args.json:
        print(json.dumps(result.to_json(args.library, turnstyle.options_key(args.descriptors, args.spectral)), indent=2))
    else:
        print(f"{args.library}: {result.added} added, {result.skipped} already stored, {len(result.failed)} failed of "
              f"{result.inputs} inputs ({result.workers} workers, {result.seconds:.1f} s)")
    return 1 if result.failed else 0


if __name__ == "__main__":
    sys.exit(main())
