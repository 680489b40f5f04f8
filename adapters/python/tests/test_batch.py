"""python3 -m turnstyle.batch on a local Dask cluster: the library `turnstyle library add` makes,
resumed, with failing inputs reported, and whole after a worker is killed mid-run."""
import os
import shutil

import pytest

distributed = pytest.importorskip("distributed")

import turnstyle
from turnstyle import batch
from conftest import assert_same_library, run_cli


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_the_batch_library_is_library_adds_and_a_rerun_skips_everything(chess, client, tmp_path):
    manifest = str(chess / "manifest.csv")
    reference = tmp_path / "add.db"
    run_cli("library", "add", reference, manifest, "--descriptors", "outline", "--quiet")
    db = tmp_path / "batch.db"
    r = batch.run(client, batch.inputs_of([manifest]), str(db), descriptors="outline")
    assert (r.added, r.skipped, r.failed, r.workers) == (15, 0, [], 2)
    assert_same_library(reference, db, tmp_path)
    again = batch.run(client, batch.inputs_of([manifest]), str(db), descriptors="outline")
    assert (again.added, again.skipped) == (0, 15)
    # The command line: the same summary as `library add --json`, exit 0.
    assert batch.main([manifest, "--library", str(db), "--local", "1", "--descriptors", "outline", "--quiet"]) == 0


def test_failing_inputs_are_reported_and_the_rest_stored(chess, client, tmp_path):
    folder = tmp_path / "set"
    shutil.copytree(chess, folder)
    piece = folder / "set02_rook.glb"
    piece.write_bytes(piece.read_bytes()[:300])  # truncated
    (folder / "set03_king.glb").unlink()  # missing
    db = tmp_path / "batch.db"
    r = batch.run(client, batch.inputs_of([str(folder / "manifest.csv")]), str(db), descriptors="outline", retries=1)
    assert r.added == 13
    failed = dict(r.failed)
    assert set(os.path.basename(s) for s in failed) == {"set02_rook.glb", "set03_king.glb"}
    assert all(e for e in failed.values())
    assert turnstyle.Library(str(db)).info()["shapes"] == 13
    assert batch.main([str(folder / "manifest.csv"), "--library", str(db), "--local", "1", "--descriptors", "outline", "--quiet"]) == 1


def test_a_worker_killed_mid_run_loses_no_result(chess, client, tmp_path):
    manifest = str(chess / "manifest.csv")
    db = tmp_path / "batch.db"
    killed = []

    def kill_one_worker(done, total):
        if done == 3 and not killed:
            victim = sorted(client.scheduler_info()["workers"])[0]
            killed.append(victim)
            try:
                client.run(os._exit, 1, workers=[victim], wait=False)
            except Exception:
                pass  # the worker is gone before it can answer

    r = batch.run(client, batch.inputs_of([manifest]), str(db), descriptors="outline", window=15, progress=kill_one_worker)
    assert killed
    assert (r.added, r.failed) == (15, [])
    reference = tmp_path / "add.db"
    run_cli("library", "add", reference, manifest, "--descriptors", "outline", "--quiet")
    assert_same_library(reference, db, tmp_path)
    client.wait_for_workers(2, timeout=60)  # the nanny restarted it


def test_usage_errors():
    with pytest.raises(SystemExit):
        batch.main(["x.csv"])  # no --library
    with pytest.raises(SystemExit):
        batch.main(["x.csv", "--library", "x.db", "--local", "0"])
    assert batch.main(["x.journal", "--library", "x.db"]) == 1
