#!/usr/bin/env python3
"""Dask batch throughput (issue 22): `python3 -m turnstyle.batch --local 1|2` against
`turnstyle library add --threads 1|2` on the same inputs, each into a fresh library, in one run.

    PYTHONPATH=build/adapters/python /usr/bin/python3 tools/bench/batch_throughput.py build/tools/turnstyle \
        [--sets 8] [--descriptors all] [--work /tmp/turnstyle_batch_bench]

Prints inputs per second of each and the ratios (2 workers / 1 worker; batch / library add),
and checks that every library holds every input. The batch's time includes starting the
LocalCluster (about 2 s), as a user's run does.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import time


def timed(cmd, env=None):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    return time.perf_counter() - t0


def main():
    p = argparse.ArgumentParser()
    p.add_argument("cli")
    p.add_argument("--sets", type=int, default=8)
    p.add_argument("--descriptors", default="all")
    p.add_argument("--work", default="/tmp/turnstyle_batch_bench")
    a = p.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    subprocess.run([a.cli, "synth", "chess", "-o", f"{a.work}/set", "--sets", str(a.sets), "--seed", "3"], check=True, stdout=subprocess.DEVNULL)
    manifest = f"{a.work}/set/manifest.csv"
    n = 5 * a.sets
    runs = {}
    for workers in (1, 2):
        db = f"{a.work}/add{workers}.db"
        runs[f"library add --threads {workers}"] = (timed([a.cli, "library", "add", db, manifest, "--descriptors", a.descriptors,
                                                            "--threads", str(workers), "--quiet"]), db)
        db = f"{a.work}/batch{workers}.db"
        runs[f"batch --local {workers}"] = (timed([sys.executable, "-m", "turnstyle.batch", manifest, "--library", db, "--local", str(workers),
                                                   "--descriptors", a.descriptors, "--quiet"]), db)
    for name, (seconds, db) in runs.items():
        info = json.loads(subprocess.run([a.cli, "library", "info", db, "--json"], capture_output=True, text=True, check=True).stdout)
        assert info["shapes"] == n, (name, info["shapes"])
        print(f"{name:<26} {seconds:8.2f} s  {n / seconds:6.2f} inputs/s")
    t = {k: v[0] for k, v in runs.items()}
    print(f"batch 2 workers / 1 worker:        {t['batch --local 1'] / t['batch --local 2']:.2f}x")
    print(f"library add 2 threads / 1 thread:  {t['library add --threads 1'] / t['library add --threads 2']:.2f}x")
    print(f"batch --local 2 / library add -t2: {t['library add --threads 2'] / t['batch --local 2']:.2f}x the throughput")


if __name__ == "__main__":
    main()
