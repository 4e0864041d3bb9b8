"""run_sweep, retry, status and query: sweeps from files, dicts and Sweep objects, resuming and
replacing, progress through Python, bound queries, the read-only refusals, an interrupted run."""

import contextlib
import io
import json
import os
import signal
import sys
import threading
import time

import pytest

import wingbeat
from conftest import FAST

KINEMATICS_AT_10 = dict(frequency_hz=5.1, elevation_amplitude_deg=36, pronation_amplitude_deg=20,
                        stroke_plane_deg=-10, extension_amplitude=1)


def test_a_sweep_round_trip_and_its_results_in_pandas(cli, fast_sweep, tmp_path):
    db = tmp_path / "fast.db"
    summary = wingbeat.run_sweep(fast_sweep, db=db, progress=False)
    assert summary["sweep"] == "fast" and summary["expanded"]
    assert (summary["done_this_run"], summary["done"], summary["pending"]) == (64, 64, 0)
    again = wingbeat.run_sweep(fast_sweep, db=db, progress=False)
    assert not again["expanded"] and again["done_this_run"] == 0
    frame = wingbeat.query("SELECT speed_mps, power_w, energy_deficit_w FROM global_solutions ORDER BY speed_mps", db=db)
    pandas = pytest.importorskip("pandas")
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame.columns) == ["speed_mps", "power_w", "energy_deficit_w"]
    assert list(frame["speed_mps"]) == [6.0, 14.0]
    # The same numbers as the command line's query.
    csv = cli("query", "SELECT power_w FROM global_solutions ORDER BY speed_mps", "--db", db, "--csv").stdout
    assert [float(x) for x in csv.split()[1:]] == list(frame["power_w"])
    status = wingbeat.status(db)
    assert list(status["name"]) == ["fast"] and list(status["done"]) == [64]


def test_a_dict_and_a_sweep_object_store_the_files_definition(fast_sweep, tmp_path):
    stored = []
    for i, definition in enumerate([fast_sweep, FAST, wingbeat.Sweep("fast", description="test sweep", speed_mps=[6, 14],
                                                                      climb_deg=0, levels=2, time_steps=200, strips=16)]):
        db = tmp_path / f"{i}.db"
        wingbeat.run_sweep(definition, db=db, progress=False)
        stored.append(wingbeat.query("SELECT definition_json, definition_hash FROM sweeps", db=db, raw=True).iloc[0].tolist())
    assert stored[0] == stored[1] == stored[2]


def test_a_sweep_with_a_bird_object_runs_resumes_and_replaces(tmp_path):
    db = tmp_path / "heavy.db"
    heavy = wingbeat.Bird.pigeon().replace(body_mass_kg=0.45)
    sweep = wingbeat.Sweep("heavy", speed_mps=[8], levels=2, time_steps=200, strips=16, bird=heavy)
    first = wingbeat.run_sweep(sweep, db=db, progress=False)
    assert first["done"] == 32
    assert wingbeat.run_sweep(sweep, db=db, progress=False)["done_this_run"] == 0
    stored = wingbeat.query("SELECT definition_json FROM sweeps WHERE name = $1", ["heavy"], db=db)
    assert stored["definition_json"][0]["bird"]["body_mass_kg"] == 0.45
    # The stored optimum is what the heavier bird needs, more than the pigeon.
    power = wingbeat.query("SELECT power_w FROM global_solutions", db=db)["power_w"][0]
    pigeon = wingbeat.solve(speed_mps=8, levels=2, time_steps=200, strips=16)["global"]["power_w"]
    assert power > pigeon
    lighter = wingbeat.Sweep("heavy", speed_mps=[8], levels=2, time_steps=200, strips=16,
                             bird=heavy.replace(body_mass_kg=0.35))
    with pytest.raises(wingbeat.ConflictError, match="replace=True"):
        wingbeat.run_sweep(lighter, db=db, progress=False)
    assert wingbeat.query("SELECT COUNT(*) AS n FROM solutions", db=db)["n"][0] > 0
    replaced = wingbeat.run_sweep(lighter, db=db, replace=True, progress=False)
    assert replaced["expanded"] and replaced["done"] == 32
    assert wingbeat.query("SELECT power_w FROM global_solutions", db=db)["power_w"][0] < power


def test_query_binds_parameters_and_decodes_json(fast_sweep, tmp_path):
    db = tmp_path / "fast.db"
    wingbeat.run_sweep(FAST, db=db, progress=False)
    rows = wingbeat.query("SELECT speed_mps, power_w FROM global_solutions WHERE speed_mps > $1 AND climb_deg = $2",
                          [10, 0], db=db)
    assert list(rows["speed_mps"]) == [14.0]
    decoded = wingbeat.query("SELECT definition_json FROM sweeps WHERE name = $1", ["fast"], db=db)["definition_json"][0]
    assert decoded["name"] == "fast" and decoded["problem"]["levels"] == 2
    raw = wingbeat.query("SELECT definition_json FROM sweeps", db=db, raw=True)["definition_json"][0]
    assert json.loads(raw) == decoded
    with pytest.raises(wingbeat.InputError, match="params"):
        wingbeat.query("SELECT $1", [object()], db=db)


def test_without_pandas_a_query_is_a_list_of_dicts(tmp_path, monkeypatch):
    db = tmp_path / "fast.db"
    wingbeat.run_sweep(FAST, db=db, progress=False)
    monkeypatch.setitem(sys.modules, "pandas", None)
    assert wingbeat.query("SELECT COUNT(*) AS n FROM jobs", db=db) == [{"n": 64}]


def test_query_refuses_what_the_command_line_refuses(cli, tmp_path):
    db = tmp_path / "fast.db"
    wingbeat.run_sweep(FAST, db=db, progress=False)
    writing = "UPDATE jobs SET state = 'pending'"
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.query(writing, db=db)
    out = cli("query", writing, "--db", db, check=False)
    assert out.returncode == 2
    assert str(refused.value) == out.stderr.strip().removeprefix("error: ")
    assert "query refused" in str(refused.value)
    with pytest.raises(wingbeat.DatabaseError, match="no such database"):
        wingbeat.query("SELECT 1", db=tmp_path / "missing.db")
    assert wingbeat.query("SELECT COUNT(*) AS n FROM jobs WHERE state = 'done'", db=db)["n"][0] == 64


def test_progress_reaches_a_callback_tqdm_and_stderr(tmp_path, monkeypatch):
    records = []
    wingbeat.run_sweep(FAST, db=tmp_path / "a.db", progress=records.append)
    assert records and records[-1]["finished"] == records[-1]["total"] == 64 and records[-1]["last"]
    assert {"done", "failed", "skipped", "elapsed_s", "rate_per_s", "eta_s"} <= set(records[-1])
    pytest.importorskip("tqdm")
    captured = io.StringIO()
    with contextlib.redirect_stderr(captured):
        wingbeat.run_sweep(FAST, db=tmp_path / "b.db", progress=True)
    assert "64/64" in captured.getvalue(), captured.getvalue()
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    # Without tqdm, a plain line on stderr, through Python (so that a notebook shows it).
    plain = io.StringIO()
    with contextlib.redirect_stderr(plain):
        wingbeat.run_sweep(FAST, db=tmp_path / "c.db", progress=True)
    assert "fast: 64 of 64 jobs (64 done, 0 failed, 0 skipped)" in plain.getvalue(), plain.getvalue()


def test_a_bad_sweep_is_refused_naming_the_file_and_key_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n[grid]\nspeed_mps = 10\nclimb_deg = 0\n[problem]\ncolour = 3\n')
    db = tmp_path / "bad.db"
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.run_sweep(bad, db=db)
    assert "bad.toml:6" in str(refused.value) and "problem.colour" in str(refused.value)
    with pytest.raises(wingbeat.InputError, match="problem.levels"):
        wingbeat.run_sweep({**FAST, "problem": {"levels": 0}}, db=db)
    with pytest.raises(wingbeat.InputError, match="colour"):
        wingbeat.Sweep("bad", speed_mps=[3], colour=3)
    with pytest.raises(wingbeat.InputError, match="threads"):
        wingbeat.run_sweep(bad, db=db, threads=0)
    assert not db.exists()


def test_ctrl_c_stops_a_sweep_within_a_second_says_how_to_resume_and_it_resumes(fast_sweep, tmp_path):
    long = tmp_path / "long.toml"
    # 32 speeds by 32 starts: a couple of seconds, so that the signal at 0.5 s lands mid-run
    # (8 speeds finish in about 0.5 s, and the signal then lands after the run).
    speeds = ", ".join(str(6 + 0.5 * i) for i in range(32))
    long.write_text(fast_sweep.read_text().replace("[6, 14]", f"[{speeds}]").replace('"fast"', '"long"'))
    db = tmp_path / "long.db"
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    begin = time.perf_counter()
    with pytest.raises(KeyboardInterrupt) as interrupted:
        wingbeat.run_sweep(long, db=db, progress=False)
    assert time.perf_counter() - begin < 0.5 + 1.0
    message = str(interrupted.value)
    assert "this run committed" in message and f"wingbeat.run_sweep({str(long)!r}, db={str(db)!r})" in message, message
    assert "--db" not in message
    partial = wingbeat.query("SELECT COUNT(*) AS n FROM jobs WHERE state = 'done'", db=db)["n"][0]
    assert f"committed {partial} done" in message
    assert wingbeat.query("SELECT COUNT(*) AS n FROM jobs WHERE state = 'running'", db=db)["n"][0] == 0
    resumed = wingbeat.run_sweep(long, db=db, progress=False)
    assert resumed["done_this_run"] + partial == 1024 and resumed["pending"] == 0
    solutions = wingbeat.query("SELECT COUNT(*) AS n, COUNT(DISTINCT job_id) AS jobs FROM solutions", db=db)
    assert solutions["n"][0] == solutions["jobs"][0] == resumed["done"]


def test_retry_runs_failed_jobs_again(tmp_path):
    db = tmp_path / "hard.db"
    # One evaluation allowed: every start fails, and is stored as failed.
    hard = {**FAST, "name": "hard", "grid": {"speed_mps": [10], "climb_deg": 0}, "solver": {"max_evaluations": 1}}
    first = wingbeat.run_sweep(hard, db=db, progress=False)
    assert first["failed"] == 32 and first["done"] == 0
    again = wingbeat.retry("hard", db=db, progress=False, max_evaluations=1000)
    assert again["retried"] == 32 and again["done"] > 0
    with pytest.raises(wingbeat.InputError, match="nowhere"):
        wingbeat.retry("nowhere", db=db, progress=False)


def test_a_progress_callback_that_raises_stops_the_run_and_it_resumes(tmp_path):
    db = tmp_path / "fast.db"

    def fails(record):
        raise ValueError("the callback's own error")

    with pytest.raises(ValueError, match="the callback's own error"):
        wingbeat.run_sweep(FAST, db=db, progress=fails)
    # The run stopped before the error came up: nothing left running, and it resumes.
    assert wingbeat.query("SELECT COUNT(*) AS n FROM jobs WHERE state = 'running'", db=db)["n"][0] == 0
    resumed = wingbeat.run_sweep(FAST, db=db, progress=False)
    assert resumed["done"] == 64 and resumed["pending"] == 0


def test_the_validation_report_and_sobol_starts_from_python(tmp_path):
    db = tmp_path / "validation.db"
    # A validation sweep by its shipped name, coarse, started from a seeded Sobol design.
    sweep = dict(FAST, name="validation-paper",
                 grid={"speed_mps": [4.46, 8, 9, 14], "climb_deg": 0},
                 problem={"start_design": "sobol", "sobol_starts": 8, "sobol_seed": 3})
    summary = wingbeat.run_sweep(sweep, db=db, progress=False)
    assert summary["done"] == 4 * 8
    starts = wingbeat.query("SELECT COUNT(DISTINCT start_index) AS n FROM jobs", db=db)
    assert int(starts["n"][0]) == 8
    out = tmp_path / "validation.md"
    files = wingbeat.report(db, out, only="validation")
    # Its two figures beside it, then the report.
    figures = tmp_path / "figures"
    assert files == [os.fspath(figures / "validation-power.svg"),
                     os.fspath(figures / "validation-frequency.svg"), os.fspath(out)]
    assert "<svg" in (figures / "validation-frequency.svg").read_text()
    text = out.read_text()
    assert "| wingbeat_frequency | 2.9 to 4.9 m/s | 6.1 to 9.6 Hz | - | Berg & Biewener 2008 |" in text
    assert "## Predictions, point power" in text and "Closest to the measurements: **paper (point power)**" in text
    with pytest.raises(ValueError, match="validation"):
        wingbeat.report(db, out, only="wake")
    with pytest.raises(ValueError, match="sobol_starts"):
        wingbeat.run_sweep(dict(sweep, problem={"sobol_starts": 8}), db=db, progress=False)


def test_a_postgresql_url_without_the_cluster_feature_says_how_to_get_it():
    # The wheel leaves the PostgreSQL driver out unless built with its `cluster` feature.
    with pytest.raises(wingbeat.DatabaseError, match="cluster"):
        wingbeat.status(db="postgres://wingbeat@localhost/nowhere")


def test_a_missing_folder_is_named_as_missing(tmp_path):
    db = tmp_path / "no-such-folder" / "x.db"
    with pytest.raises(wingbeat.DatabaseError, match="no-such-folder does not exist") as raised:
        wingbeat.run_sweep(wingbeat.Sweep("missing-folder", speed_mps=[10], levels=1), db=db)
    assert "read-only" not in str(raised.value)


def test_query_parameters_are_positional_and_must_match_the_placeholders(tmp_path):
    db = tmp_path / "fast.db"
    wingbeat.run_sweep(FAST, db=db, progress=False)
    with pytest.raises(wingbeat.InputError, match="by position") as refused:
        wingbeat.query("SELECT * FROM jobs WHERE state = $1", {"state": "done"}, db=db)
    assert refused.value.key == "params"
    with pytest.raises(wingbeat.InputError, match="by position"):
        wingbeat.query("SELECT * FROM jobs WHERE state = $1", "done", db=db)
    # Too few and too many are refused alike, naming what the query asks for.
    for params in ([], ["done", 3]):
        with pytest.raises(wingbeat.InputError) as refused:
            wingbeat.query("SELECT COUNT(*) AS n FROM jobs WHERE state = $1", params, db=db)
        assert refused.value.key == "params" and "$1" in str(refused.value), str(refused.value)
    assert wingbeat.query("SELECT COUNT(*) AS n FROM jobs WHERE state = $1", ("done",), db=db)["n"][0] == 64


def test_check_pull_and_upgrade_from_python(tmp_path):
    db = tmp_path / "fast.db"
    wingbeat.run_sweep(FAST, db=db, progress=False)
    report = wingbeat.check(db)
    assert report["whole"] and report["integrity_checked"] and report["unreadable"] == []
    assert [(s["name"], s["jobs"], s["problems"]) for s in report["sweeps"]] == [("fast", 64, [])]
    copy = tmp_path / "copy.db"
    pulled = wingbeat.pull(db, copy)
    assert pulled["sweeps_copied"] == 1 and pulled["solutions_added"] == report["sweeps"][0]["solutions"]
    # Pulled again it duplicates nothing.
    assert wingbeat.pull(db, copy)["solutions_added"] == 0
    assert wingbeat.query("SELECT COUNT(*) AS n FROM solutions", db=copy)["n"][0] == pulled["solutions_added"]
    assert wingbeat.upgrade(copy) == {"budgets_filled": 0, "checksums_filled": 0}
    with pytest.raises(wingbeat.InputError, match="nowhere"):
        wingbeat.pull(db, copy, sweeps=["nowhere"])


def test_messages_speak_python_not_the_command_line(tmp_path):
    missing = tmp_path / "missing.db"
    with pytest.raises(wingbeat.DatabaseError) as raised:
        wingbeat.status(db=missing)
    assert "wingbeat.run_sweep" in str(raised.value) and "--db" not in str(raised.value)
    # A damaged file: the advice is a call of this package, not a shell command.
    db = tmp_path / "fast.db"
    wingbeat.run_sweep(FAST, db=db, progress=False)
    data = bytearray(db.read_bytes())
    page = 4096
    for start in range(2 * page, len(data) - page, page):
        data[start + 100:start + 400] = b"\xff" * 300
    db.write_bytes(bytes(data))
    with pytest.raises(wingbeat.DatabaseError) as raised:
        wingbeat.query("SELECT * FROM solutions", db=db)
    message = str(raised.value)
    assert "wingbeat.check(" in message and "wingbeat db" not in message and "--" not in message, message
    assert not wingbeat.check(db)["whole"]


def test_unknown_keywords_suggest_the_closest_name(tmp_path):
    with pytest.raises(wingbeat.InputError, match="did you mean `levels`") as refused:
        wingbeat.Sweep("typo", speed_mps=[3], levles=2)
    assert refused.value.key == "levles"
    listed = str(refused.value).split("takes ")[1].split(", ")
    assert len(listed) == len(set(listed)) and "bird" in listed, listed
    with pytest.raises(wingbeat.InputError, match="did you mean `time_steps`"):
        wingbeat.evaluate(speed_mps=10, time_step=100, **KINEMATICS_AT_10)
    # A key of a dict sweep is named by its path in the dict; there is no file line to name.
    never = tmp_path / "never.db"
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.run_sweep({**FAST, "grid": {"speed_mps": [6], "climb_dge": 0}}, db=never, progress=False)
    assert refused.value.key == "grid.climb_deg" and refused.value.line is None
    assert "missing (is `climb_dge` meant to be `climb_deg`?)" in str(refused.value)
    with pytest.raises(wingbeat.InputError, match="did you mean `climb_deg`") as refused:
        wingbeat.run_sweep({**FAST, "grid": {"speed_mps": [6], "climb_deg": 0, "climb_dg": 0}},
                           db=never, progress=False)
    assert refused.value.key == "grid.climb_dg"
    assert not never.exists()


def test_a_dict_sweep_takes_bird_and_polar_objects_where_the_file_takes_paths(tmp_path):
    heavy = wingbeat.Bird.pigeon().replace(body_mass_kg=0.45)
    db = tmp_path / "objects.db"
    sweep = {**FAST, "grid": {"speed_mps": [10], "climb_deg": 0},
             "model": {**FAST["model"], "bird": heavy, "polar": wingbeat.Polar.default()}}
    wingbeat.run_sweep(sweep, db=db, progress=False)
    stored = wingbeat.query("SELECT definition_json FROM sweeps", db=db)["definition_json"][0]
    assert stored["bird"]["body_mass_kg"] == 0.45


def test_a_bird_pickles_copies_and_shows_its_fields(tmp_path):
    import copy
    import pickle
    heavy = wingbeat.Bird.pigeon().replace(body_mass_kg=0.45)
    assert pickle.loads(pickle.dumps(heavy)) == heavy and copy.deepcopy(heavy) == heavy
    assert heavy.body_mass_kg == 0.45 and heavy != wingbeat.Bird.pigeon()
    with pytest.raises(AttributeError, match="did you mean `body_mass_kg`"):
        heavy.body_mass
    polar = wingbeat.Polar.default()
    assert pickle.loads(pickle.dumps(polar)) == polar and copy.deepcopy(polar) == polar
    csv = tmp_path / "polar.csv"
    csv.write_text(polar.text)
    assert wingbeat.Polar.from_csv(csv) == wingbeat.Polar.from_csv(csv) == polar
    again = wingbeat.Polar.from_text(polar.text)
    assert again == polar and again.coefficients(5, 1e5) == polar.coefficients(5, 1e5)
    # A frame's settings hold the bird: pandas deep-copies them with the frame.
    pandas = pytest.importorskip("pandas")
    frame = wingbeat.evaluate(speed_mps=[8, 10], bird=heavy, **KINEMATICS_AT_10)
    assert frame.head(1).attrs["settings"]["bird"] == heavy
    assert copy.deepcopy(frame).attrs["settings"]["bird"] == heavy
