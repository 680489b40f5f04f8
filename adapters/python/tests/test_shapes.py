"""Features, models and libraries from Python give the CLI's JSON for the same files."""
import numpy as np
import pytest

import turnstyle
from conftest import run_cli

OUTLINE = ("--descriptors", "outline")  # the cheap metric set: what is compared does not depend on it


@pytest.fixture(scope="module")
def model(chess, tmp_path_factory):
    """A model file trained by the CLI on the manifest, and its --json summary."""
    path = tmp_path_factory.mktemp("model") / "chess.model"
    summary = run_cli("train", chess / "manifest.csv", "-o", path, *OUTLINE, "--quiet", "--json")
    return path, summary


def test_train_gives_the_clis_model(chess, model, tmp_path):
    path, cli = model
    mine = turnstyle.train(tmp_path / "py.model", manifest=str(chess / "manifest.csv"), descriptors="outline")
    assert mine["model"] == str(tmp_path / "py.model")
    mine.pop("model"), cli.pop("model")
    assert mine == cli
    assert (tmp_path / "py.model").read_bytes() == path.read_bytes()


def test_train_outline_metrics_as_the_cli(chess, model, tmp_path):
    _, both = model
    assert both["outline"] == "height+width"
    assert [m["name"] for m in both["metrics"]] == ["outline_ctiw", "outline_ctiw_width"]
    cli = run_cli("train", chess / "manifest.csv", "-o", tmp_path / "cli.model", *OUTLINE, "--outline", "height", "--quiet", "--json")
    mine = turnstyle.train(tmp_path / "py.model", manifest=str(chess / "manifest.csv"), descriptors="outline", outline="height")
    assert mine["outline"] == "height" and [m["name"] for m in mine["metrics"]] == ["outline_ctiw"]
    assert (tmp_path / "py.model").read_bytes() == (tmp_path / "cli.model").read_bytes()
    mine.pop("model"), cli.pop("model")
    assert mine == cli
    with pytest.raises(turnstyle.Error, match="unknown outline metrics 'width'"):
        turnstyle.train(tmp_path / "bad.model", manifest=str(chess / "manifest.csv"), descriptors="outline", outline="width")


def test_train_with_a_prior_carries_its_metrics_as_the_cli(chess, model, tmp_path):
    """One set plus one function known learn no label metric; prior= carries the prior model's."""
    prior, _ = model
    lines = (chess / "manifest.csv").read_text().splitlines()
    header, rows = lines[0], [r.split(",") for r in lines[1:]]
    first_set, first_function = rows[0][1], rows[0][2]
    known = [r for r in rows if r[1] == first_set or r[2] == first_function]
    (chess / "known.csv").write_text("\n".join([header] + [",".join(r) for r in known]) + "\n")
    alone = turnstyle.train(tmp_path / "alone.model", manifest=str(chess / "known.csv"), descriptors="outline")
    assert not alone["label_metric"]["function"]["learned"] and "prior" not in alone
    mine = turnstyle.train(tmp_path / "py.model", manifest=str(chess / "known.csv"), descriptors="outline", prior=str(prior))
    cli = run_cli("train", chess / "known.csv", "-o", tmp_path / "cli.model", *OUTLINE, "--prior", prior, "--quiet", "--json")
    assert mine["prior"] == {"path": str(prior), "learned_on": sorted({r[1] for r in rows}, key=[r[1] for r in rows].index),
                             "carried_function": True, "carried_style": True}
    assert mine["label_metric"]["function"]["learned"] and mine["label_metric"]["style"]["learned"]
    assert (tmp_path / "py.model").read_bytes() == (tmp_path / "cli.model").read_bytes()
    mine.pop("model"), cli.pop("model")
    assert mine == cli
    with pytest.raises(turnstyle.Error):
        turnstyle.train(tmp_path / "bad.model", manifest=str(chess / "known.csv"), descriptors="3d", prior=str(prior))


def test_classify_sort_and_replace_give_the_clis_json(chess, model, tmp_path):
    path, _ = model
    queries = [str(chess / "set01_rook.glb"), str(chess / "set03_queen.glb")]
    assert turnstyle.classify(queries, model=str(path)) == run_cli("classify", "--model", path, *queries, "--quiet", "--json")
    manifest = tmp_path / "sort.csv"
    # Three pieces of a set the model does not know (its style named for the first): every
    # label of the model's styles is taken, so the sort puts them into the new style.
    manifest.write_text("path,style,function\nset02_pawn.glb,newset,\nset02_rook.glb,,\nset02_king.glb,,\n".replace(
        "set02_", str(chess / "set02_")))
    for multistep in (False, True):
        flags = ["--multistep"] if multistep else []
        assert turnstyle.sort(str(manifest), model=str(path), multistep=multistep) == run_cli(
            "sort", "--model", path, manifest, *flags, "--quiet", "--json")
    patient = tmp_path / "patient.csv"
    patient.write_text("path,style,function\n" + "".join(f"{chess / f'set03_{f}.glb'},,{f}\n" for f in ("pawn", "rook", "bishop")))
    for strategy in ("average", "weighted", "best"):
        assert turnstyle.replace(str(patient), "king", model=str(path), strategy=strategy, top=3) == run_cli(
            "replace", "--model", path, "--patient", patient, "--missing", "king", "--strategy", strategy, "--top", 3,
            "--quiet", "--json")


def test_errors_carry_the_librarys_code_and_message(chess, model, tmp_path):
    path, _ = model
    with pytest.raises(turnstyle.Error) as e:
        turnstyle.classify([str(chess / "set01_rook.glb")], model=str(tmp_path / "missing.model"))
    assert e.value.code == "not_found" and "missing.model" in e.value.message
    damaged = tmp_path / "damaged.model"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x40
    damaged.write_bytes(bytes(data))
    with pytest.raises(turnstyle.Error) as e:
        turnstyle.classify([str(chess / "set01_rook.glb")], model=str(damaged))
    assert e.value.code == "corrupted"
    with pytest.raises(turnstyle.Error) as e:
        turnstyle.classify([str(chess / "set01_rook.glb")], model=str(path), library="x.db")
    assert e.value.code == "invalid_argument"
    with pytest.raises(turnstyle.Error):
        turnstyle.replace(str(chess / "manifest.csv"), "king", model=str(path), strategy="cheapest")
    assert isinstance(e.value, RuntimeError)


def test_file_features_are_what_library_add_stores(chess, tmp_path):
    cli_db = tmp_path / "cli.db"
    run_cli("library", "add", cli_db, chess / "manifest.csv", *OUTLINE, "--quiet")
    py_db = tmp_path / "py.db"
    import csv
    with open(chess / "manifest.csv") as f:
        entries = list(csv.DictReader(f))
    rows = []
    for e in entries:
        source = str((chess / e["path"]).resolve())
        r = turnstyle.file_features(source, descriptors="outline")
        assert r["sha256"] == turnstyle.sha256_file(source)
        assert turnstyle.feature_options(r["features"]) == r["options"]
        rows.append({"source": source, "sha256": r["sha256"], "features": r["features"], "style": e["style"], "function": e["function"]})
    with turnstyle.Library(str(py_db), create=True) as lib:
        assert lib.add_all(rows) == list(range(1, len(rows) + 1))
        assert lib.contains(rows[0]["sha256"], descriptors="outline")
        assert not lib.contains(rows[0]["sha256"], descriptors="3d")
        with pytest.raises(turnstyle.Error) as e:
            lib.add(**rows[0])  # stored already
        assert e.value.code == "invalid_argument"
        info = lib.info()
    cli_info = run_cli("library", "info", cli_db, "--json")
    for key in ("shapes", "styles", "functions", "options", "schema"):
        assert info[key] == cli_info[key]
    # The same shapes in the same order: the exported manifests and the trained models agree.
    run_cli("library", "export", cli_db, tmp_path / "cli.csv")
    run_cli("library", "export", py_db, tmp_path / "py.csv")
    assert (tmp_path / "cli.csv").read_text() == (tmp_path / "py.csv").read_text()
    a = turnstyle.train(tmp_path / "a.model", library=str(cli_db), descriptors="outline")
    b = turnstyle.train(tmp_path / "b.model", library=str(py_db), descriptors="outline")
    assert (tmp_path / "a.model").read_bytes() == (tmp_path / "b.model").read_bytes()
    assert a["metrics"] == b["metrics"]


def test_a_learned_library_answers_as_the_cli(chess, tmp_path):
    db = tmp_path / "lib.db"
    run_cli("library", "add", db, chess / "manifest.csv", *OUTLINE, "--quiet")
    with turnstyle.Library(str(db)) as lib:
        learned = lib.learn(descriptors="outline")
    assert learned == run_cli("library", "learn", db, *OUTLINE, "--json")
    queries = [str(chess / "set02_bishop.glb")]
    assert turnstyle.classify(queries, library=str(db), descriptors="outline") == run_cli(
        "classify", "--library", db, *OUTLINE, *queries, "--quiet", "--json")
    assert turnstyle.classify(queries, library=str(db), descriptors="outline", functions=["bishop", "pawn"]) == run_cli(
        "classify", "--library", db, *OUTLINE, "--function", "bishop,pawn", *queries, "--quiet", "--json")
    manifest = tmp_path / "sort.csv"
    manifest.write_text(f"path,style,function\n{chess / 'set02_pawn.glb'},newset,\n{chess / 'set02_rook.glb'},,\n")
    assert turnstyle.sort(str(manifest), library=str(db), descriptors="outline", multistep=True) == run_cli(
        "sort", "--library", db, *OUTLINE, manifest, "--multistep", "--quiet", "--json")
    # 15 shapes have 105 pairs: through the index, the styles nearest to the batch that fit in 50
    # (as the CLI sorts); without an index, the library held whole, which does not fit.
    assert turnstyle.sort(str(manifest), library=str(db), descriptors="outline", max_pairs=50) == run_cli(
        "sort", "--library", db, *OUTLINE, manifest, "--max-pairs", 50, "--quiet", "--json")
    unindexed = tmp_path / "unindexed.db"
    run_cli("library", "add", unindexed, chess / "manifest.csv", *OUTLINE, "--quiet")
    with turnstyle.Library(str(unindexed)) as lib:
        lib.learn(descriptors="outline", index=False)
    with pytest.raises(turnstyle.Error) as e:
        turnstyle.sort(str(manifest), library=str(unindexed), descriptors="outline", max_pairs=50)
    assert e.value.code == "limit_exceeded"
    patient = tmp_path / "patient.csv"
    patient.write_text("path,style,function\n" + "".join(f"{chess / f'set01_{f}.glb'},,{f}\n" for f in ("pawn", "queen")))
    assert turnstyle.replace(str(patient), "rook", library=str(db), descriptors="outline", top=2) == run_cli(
        "replace", "--library", db, *OUTLINE, "--patient", patient, "--missing", "rook", "--top", 2, "--quiet", "--json")
    with pytest.raises(turnstyle.Error) as e:
        turnstyle.classify(queries, library=str(db), descriptors="3d")  # nothing learned for these options
    assert "library learn" in e.value.message


def test_library_refusals(tmp_path):
    not_a_library = tmp_path / "notes.txt"
    not_a_library.write_text("not a database\n" * 100)
    with pytest.raises(turnstyle.Error) as e:
        turnstyle.Library(str(not_a_library))
    assert e.value.code == "unsupported"
    assert not_a_library.read_text() == "not a database\n" * 100
    with pytest.raises(turnstyle.Error) as e:
        turnstyle.Library(str(tmp_path / "missing.db"))
    assert e.value.code == "not_found"
    lib = turnstyle.Library(str(tmp_path / "new.db"), create=True)
    with pytest.raises(turnstyle.Error) as e:
        lib.add("a.glb", "0" * 64, b"not a feature blob")
    assert e.value.code in ("parse_error", "corrupted")
    lib.close()
    with pytest.raises(turnstyle.Error):
        lib.info()


def test_features_of_arrays_equal_features_of_the_file(chess):
    path = chess / "set01_pawn.glb"
    V, F = turnstyle.read_mesh(path)
    blob = turnstyle.features(V, F, descriptors="outline")
    assert blob == turnstyle.file_features(path, descriptors="outline")["features"]
    assert turnstyle.features(V + np.array([5.0, -2.0, 1.0]), F, descriptors="outline") != b""  # any placement is accepted
