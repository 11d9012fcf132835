"""A sweep's output folder holds one study's results, and what cannot run is refused early.

Each refusal below must come before any point runs (the workers of the shared cluster run
no task: their point counters do not move), leave the folder byte for byte as it was, and
exit with the "could not run" status; the study record and the start-value checks are
python/etsmc_sweep/identity.py and variables.py.
"""

from __future__ import annotations

import pathlib
import shutil
import sys
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from etsmc_sweep import cli, runner  # noqa: E402

import distributed  # noqa: E402

STUDY_A = """
[study]
example = "va"
T = 1.5
[grid]
"controller.gamma" = [1.0, 2.0]
"""

STUDY_B = """
[study]
example = "vb"
T = 1.5
[grid]
"controller.gamma" = [3.0]
"""


@pytest.fixture(scope="module")
def cluster():
    lc = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1", silence_logs=40)
    client = distributed.Client(lc)
    yield lc, client
    client.close()
    lc.close()


def _points_run(client) -> int:
    """Points the cluster's workers have run so far (their runner's counters)."""
    return sum(s["points"] for s in client.run(lambda: dict(runner.STATS)).values())


def _snapshot(directory: pathlib.Path) -> dict:
    return {str(p.relative_to(directory)): p.read_bytes()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def _sweep(study: pathlib.Path, out: pathlib.Path, lc, dist: pathlib.Path, *extra) -> int:
    return cli.main([str(study), "--out", str(out), "--scheduler", lc.scheduler_address,
                     "--dist", str(dist), "--no-progress", *extra])


def _write(path: pathlib.Path, text: str) -> pathlib.Path:
    path.write_text(text)
    return path


@pytest.fixture
def folder_of_a(tmp_path, cluster, etsmc_fmu):
    """A folder holding the finished results of study A (exit status 0: all points ok)."""
    lc, _client = cluster
    out = tmp_path / "o"
    assert _sweep(_write(tmp_path / "a.toml", STUDY_A), out, lc, etsmc_fmu.parent) \
        == cli.EXIT_OK == 0
    assert (out / "study.json").is_file() and (out / "results.csv").read_text().count("\n") == 3
    return out


def _refused(capsys, run, out, client, *expected) -> str:
    before, ran = _snapshot(out), _points_run(client)
    capsys.readouterr()
    assert run() == cli.EXIT_CANNOT_RUN == 2
    err = capsys.readouterr().err
    for text in expected:
        assert text in err, err
    assert _snapshot(out) == before, "the refused run changed the folder"
    assert _points_run(client) == ran, "a point ran before the refusal"
    return err


def test_another_study_resumed_or_run_into_the_folder_is_refused(tmp_path, cluster, etsmc_fmu,
                                                                 folder_of_a, capsys):
    lc, client = cluster
    b = _write(tmp_path / "b.toml", STUDY_B)
    for extra in (["--resume"], []):
        _refused(capsys, lambda: _sweep(b, folder_of_a, lc, etsmc_fmu.parent, *extra),
                 folder_of_a, client, "another study", 'example: "va" there, "vb" here',
                 "grid controller.gamma: [1.0,2.0] there, [3.0] here", "--out NEW_DIR")
    # the same study without --resume: refused too (the table exists)
    a = tmp_path / "a.toml"
    _refused(capsys, lambda: _sweep(a, folder_of_a, lc, etsmc_fmu.parent), folder_of_a,
             client, "already holds results of this study: pass --resume")
    # ... and with it: nothing left to run, nothing changes, all ok
    before = _snapshot(folder_of_a)
    assert _sweep(a, folder_of_a, lc, etsmc_fmu.parent, "--resume") == cli.EXIT_OK
    after = _snapshot(folder_of_a)
    assert after["results.csv"] == before["results.csv"]
    assert after["study.json"] == before["study.json"]


def _other_fmus(tmp_path, etsmc_fmu, plant_fmu) -> pathlib.Path:
    """The same FMUs with one extra documentation file in the controller's archive: other
    bytes, another SHA-256."""
    d = tmp_path / "other_dist"
    d.mkdir()
    shutil.copy(etsmc_fmu, d / "etsmc.fmu")
    shutil.copy(plant_fmu, d / "lti_plant.fmu")
    with zipfile.ZipFile(d / "etsmc.fmu", "a") as z:
        z.writestr("documentation/note.txt", "a rebuilt controller\n")
    return d


EDITS = [   # (what the edited study file says, what the refusal must name)
    (STUDY_A.replace("T = 1.5", "T = 1.6"), "T: 1.5 there, 1.6 here"),
    (STUDY_A.replace("T = 1.5", 'T = 1.5\nh = 2e-3'), "h: 0.001 there, 0.002 here"),
    (STUDY_A.replace("T = 1.5", 'T = 1.5\ncoupling = "hold"'),
     'coupling: "derivative" there, "hold" here'),
    (STUDY_A + '[fixed]\n"plant.dAmplitude" = 0.6\n',
     'fixed plant.dAmplitude: null there, 0.6 here'),
    (STUDY_A.replace("[1.0, 2.0]", "[1.0, 4.0]"),
     "grid controller.gamma: [1.0,2.0] there, [1.0,4.0] here"),
]


def test_an_edited_study_or_other_fmus_resumed_is_refused(tmp_path, cluster, etsmc_fmu, plant_fmu,
                                                          folder_of_a, capsys):
    lc, client = cluster
    for k, (text, named) in enumerate(EDITS):
        edited = _write(tmp_path / f"edit{k}.toml", text)
        _refused(capsys, lambda: _sweep(edited, folder_of_a, lc, etsmc_fmu.parent, "--resume"),
                 folder_of_a, client, "another study", named, "--out NEW_DIR")
    other = _other_fmus(tmp_path, etsmc_fmu, plant_fmu)
    a = tmp_path / "a.toml"
    _refused(capsys, lambda: _sweep(a, folder_of_a, lc, other, "--resume"), folder_of_a, client,
             "another study", "fmus controller:", "--out NEW_DIR")


def test_a_folder_without_a_study_record_is_refused(tmp_path, cluster, etsmc_fmu, folder_of_a,
                                                    capsys):
    """A table as a sweep that recorded no study left it: its rows cannot be matched."""
    lc, client = cluster
    (folder_of_a / "study.json").unlink()
    _refused(capsys, lambda: _sweep(tmp_path / "a.toml", folder_of_a, lc, etsmc_fmu.parent,
                                    "--resume"),
             folder_of_a, client, "has no study record", "--out NEW_DIR")


TYPOS = STUDY_A + """
"controller.gamam" = [0.5, 2.0]
"controller.trigger" = [2, 7, 9]
[fixed]
"controller.CB" = 2.0
"controller.startOnSurface" = 1
"plant.x0" = [1.0, 0.0, 0.0]
"""


def test_names_and_values_the_fmus_refuse_stop_the_study(tmp_path, cluster, etsmc_fmu,
                                                         folder_of_a, capsys):
    lc, client = cluster
    typos = _write(tmp_path / "typos.toml", TYPOS)
    want = ["controller.gamam = 0.5, 2.0: etsmc.fmu (etsmc) has no variable 'gamam' "
            "(did you mean gamma?) [12 of 12 points]",
            "controller.trigger = 7, 9: 'trigger' of etsmc.fmu (etsmc) is above its declared "
            "max 4 [8 of 12 points]",
            "controller.CB = 2.0: 'CB' of etsmc.fmu (etsmc) is a calculatedParameter variable",
            "controller.startOnSurface = 1.0: 'startOnSurface' of etsmc.fmu (etsmc) is Boolean",
            "plant.x0 (element x0[3]) = 0.0: lti_plant.fmu (lti_plant) has no variable 'x0[3]'",
            "5 start value problem(s)", "no point was run"]
    # into a folder of results: refused, the folder untouched
    err = _refused(capsys, lambda: _sweep(typos, folder_of_a, lc, etsmc_fmu.parent, "--resume"),
                   folder_of_a, client, *want)
    assert len(err.strip().splitlines()) == 6, err      # one line per problem, and the total
    # into a new folder: refused before the folder is made
    fresh = tmp_path / "fresh"
    ran = _points_run(client)
    assert _sweep(typos, fresh, lc, etsmc_fmu.parent) == cli.EXIT_CANNOT_RUN
    assert not fresh.exists() and _points_run(client) == ran
    # a single misspelled name is enough
    one = _write(tmp_path / "one.toml", STUDY_A.replace('"controller.gamma"', '"controller.gamam"'))
    _refused(capsys, lambda: _sweep(one, folder_of_a, lc, etsmc_fmu.parent, "--resume"),
             folder_of_a, client, "has no variable 'gamam'", "1 start value problem(s)")
