"""solve: the command line's numbers to the bit, arrays of conditions, tables, its refusals,
the GIL released, Ctrl-C."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import wingbeat


def test_solve_is_solve_json_to_the_bit(cli_json):
    ours = wingbeat.solve(speed_mps=16, levels=2, threads=2)
    theirs = cli_json("solve", "--speed", 16, "--levels", 2)
    assert ours == theirs
    assert len(ours["runs"]) == 32 and ours["global"]["class"] == "global"
    assert ours.settings["levels"] == 2 and ours.version == wingbeat.__version__
    assert ours.settings["accuracy"] == 1e-10 and ours.settings["time_steps"] == 400


def test_runs_are_a_table_and_an_optimum_feeds_back_into_evaluate():
    pandas = pytest.importorskip("pandas")
    solution = wingbeat.solve(speed_mps=10, levels=2, starts=[0, 9, 20])
    runs = solution.runs
    assert isinstance(runs, pandas.DataFrame) and list(runs["start_index"]) == [0, 9, 20]
    best = solution["global"]
    again = wingbeat.evaluate(speed_mps=10, **{k: best[k] for k in wingbeat.KINEMATICS})
    assert again["power_w"] == pytest.approx(best["power_w"], rel=1e-12)
    assert abs(again["residual_x_n"]) < 1e-6 and abs(again["residual_z_n"]) < 1e-6


def test_arrays_of_conditions_are_one_solve_each():
    pandas = pytest.importorskip("pandas")
    many = wingbeat.solve(speed_mps=np.array([8.0, 14.0]), climb_deg=[0, 10], levels=2, starts=[0, 5])
    assert isinstance(many, wingbeat.Solutions) and len(many) == 2
    globals_ = many.globals
    assert isinstance(globals_, pandas.DataFrame)
    assert list(globals_["speed_mps"]) == [8.0, 14.0] and list(globals_["climb_deg"]) == [0.0, 10.0]
    one = wingbeat.solve(speed_mps=14, climb_deg=10, levels=2, starts=[0, 5])
    assert many[1] == one and globals_["power_w"][1] == one["global"]["power_w"]
    assert len(many.runs) == 4 and many.settings == one.settings
    # Climbing costs more than level flight at the same speed.
    level = wingbeat.solve(speed_mps=14, levels=2, starts=[0, 5])
    assert one["global"]["power_w"] > level["global"]["power_w"]


def test_fixed_variables_bounds_and_model_options_are_the_flags(cli_json):
    ours = wingbeat.solve(
        speed_mps=10,
        climb_deg=5,
        levels=2,
        starts=[0, 5, 15],
        fix={"extension_amplitude": 0.25},
        bounds={"frequency_hz": (3, 9.4)},
        power="distributed",
        threads=1,
    )
    theirs = cli_json(
        "solve", "--speed", 10, "--climb", 5, "--levels", 2, "--starts", "0,5,15",
        "--fix", "extension_amplitude=0.25", "--bound", "frequency_hz=3:9.4",
        "--power", "distributed", "--threads", 1,
    )
    assert ours == theirs
    assert all(run["extension_amplitude"] == 0.25 for run in ours["runs"])


@pytest.mark.parametrize(
    "options, argument",
    [
        ({"levels": 0}, "levels"),
        ({"levels": 2.5}, "levels"),
        ({"starts": [0, 400]}, "starts"),
        ({"fix": {"wingspan": 3}}, "wingspan"),
        ({"fix": {"extension_amplitude": 2}}, "fix['extension_amplitude']"),
        ({"bounds": {"frequency_hz": (3, 200)}}, "bounds['frequency_hz']"),
        ({"bounds": {"frequency_hz": (9, 3)}}, "bounds['frequency_hz']"),
        ({"threads": 0}, "threads"),
        ({"accuracy": 0}, "accuracy"),
        ({"max_evaluations": 0}, "max_evaluations"),
        ({"restarts": 11}, "restarts"),
        ({"speed_mps": -1}, "speed_mps"),
        ({"power": "none"}, "power"),
        ({"speed_mps": [3, 4], "climb_deg": [0, 1, 2]}, "speed_mps"),
    ],
)
def test_every_bad_option_raises_input_error_naming_it(options, argument):
    arguments = {"speed_mps": 10, "levels": 2, **options}
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.solve(**arguments)
    assert argument in str(refused.value), str(refused.value)


def test_solve_releases_the_gil_so_python_runs_beside_it():
    # Not a timing: while a solve runs in another thread, this thread's Python code, which needs
    # the GIL, keeps running. With the GIL held for the solve it could not run at all meanwhile.
    done = threading.Event()
    worker = threading.Thread(target=lambda: (wingbeat.solve(speed_mps=13.6, levels=2, threads=1), done.set()))
    worker.start()
    steps_while_solving = 0
    while not done.is_set():
        steps_while_solving += 1
        time.sleep(0.001)
    worker.join()
    assert steps_while_solving >= 20, f"only {steps_while_solving} Python steps during the solve"


def test_ctrl_c_interrupts_a_solve_within_a_second_and_returns_nothing_partial():
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    begin = time.perf_counter()
    with pytest.raises(KeyboardInterrupt, match="nothing partial is returned"):
        wingbeat.solve(speed_mps=[10, 20], levels=3, threads=1)
    assert time.perf_counter() - begin < 0.3 + 1.0


def test_a_freed_asymmetry_feeds_back_into_evaluate_and_draw():
    # A problem that frees the share carries it in its runs, with the paper's offsets; the
    # optimum re-evaluates to its stored power with the same keys.
    solution = wingbeat.solve(speed_mps=10, bounds={"downstroke_share": [0.35, 0.65]},
                              start_design="sobol", sobol_starts=4)
    best = solution.best
    assert best is not None and best["elevation_offset_deg"] == 0 and best["pronation_offset_deg"] == 0
    beat = {k: best[k] for k in ("speed_mps", *wingbeat.KINEMATICS, *wingbeat.ASYMMETRY) if k in best}
    beat["speed_mps"] = 10
    again = wingbeat.evaluate(**beat)
    assert abs(again["power_w"] - best["power_w"]) <= 1e-9 * best["power_w"]
    assert again["downstroke_share"] == best["downstroke_share"]
    assert f"τ {best['downstroke_share']:.2f}" in wingbeat.draw(**beat, phases=2)


COARSE = dict(levels=2, time_steps=60, strips=8)


def test_every_key_a_result_has_passes_back_and_outputs_are_ignored_by_name():
    solution = wingbeat.solve(speed_mps=10, starts=[0, 9, 20], **COARSE)
    best = solution.best
    # The optimum of a coarse solve, re-evaluated with its settings, is its own power.
    again = wingbeat.evaluate(speed_mps=solution["speed_mps"], **solution.settings, **best)
    assert again["power_w"] == pytest.approx(best["power_w"], rel=1e-12)
    assert wingbeat.evaluate(**again, **again.settings) == again
    # A run feeds `draw` and `trace` as it is (the issue's `draw(speed_mps=10, **run)`).
    run = solution.runs.iloc[0].to_dict() if wingbeat._common._pandas() else solution["runs"][0]
    assert wingbeat.draw(speed_mps=10, **run, phases=1).startswith("<svg")
    trace = wingbeat.trace(speed_mps=10, **run, **solution.settings)
    assert len(trace) == COARSE["time_steps"]
    # A solve's result and settings give the same solve again.
    assert wingbeat.solve(**solution, **solution.settings, starts=[0, 9, 20]) == solution
    # The docstring names the keywords solve takes.
    assert "``fix``" in wingbeat.solve.__doc__ and "``fixed``" not in wingbeat.solve.__doc__
    # Every key a result has is an input, a setting or a named output.
    inputs = {"speed_mps", "climb_deg", *wingbeat.KINEMATICS, *wingbeat.ASYMMETRY}
    keys = set(again) | set(best) | set(solution)
    table = wingbeat.evaluate(**{**again, "speed_mps": [8, 10]})
    keys |= set(table.keys() if isinstance(table, dict) else table.columns)
    assert keys - inputs - set(wingbeat.OUTPUT_KEYS) == set()
    assert set(table.keys() if isinstance(table, dict) else table.columns) == set(again)
    # solve finds the wingbeat: a variable passed to it is refused with the way to hold it.
    with pytest.raises(wingbeat.InputError, match=r"fix=\{'frequency_hz': value\}"):
        wingbeat.solve(speed_mps=10, frequency_hz=8, **COARSE)


def test_settings_use_the_keywords_names_and_reproduce_a_sobol_solve_with_a_fixed_variable():
    solution = wingbeat.solve(speed_mps=12, start_design="sobol", sobol_starts=3, sobol_seed=7,
                              fix={"extension_amplitude": 0.5}, sigma_max_deg=10,
                              bird=wingbeat.Bird.pigeon().replace(body_mass_kg=0.45),
                              time_steps=60, strips=8)
    settings = solution.settings
    option_keys = set(wingbeat.OPTIONS)
    assert set(settings) == option_keys, set(settings) ^ option_keys
    assert settings["fix"] == {"extension_amplitude": 0.5} and settings["sobol_seed"] == 7
    assert settings["sigma_max_deg"] == 10 and settings["bird"].body_mass_kg == 0.45
    assert set(settings["bounds"]) == set(wingbeat.KINEMATICS)
    assert wingbeat.solve(**solution, **settings) == solution
    # An asymmetry variable a problem frees is in its bounds; the others keep the paper's.
    freed = wingbeat.solve(speed_mps=12, bounds={"downstroke_share": [0.4, 0.6]}, starts=[0],
                           time_steps=60, strips=8)
    assert set(freed.settings["bounds"]) == {*wingbeat.KINEMATICS, "downstroke_share"}
    assert wingbeat.solve(**freed, **freed.settings, starts=[0]) == freed


def test_results_suit_a_notebook():
    solution = wingbeat.solve(speed_mps=10, starts=[0, 9], **COARSE)
    shown = repr(solution)
    assert shown.startswith("Solution(speed_mps=10.0, climb_deg=0.0: ") and "2 of 2 starts converged" in shown
    assert "\n" not in shown
    page = solution._repr_html_()
    assert f"{solution.best['power_w']:.4g}" in page and "levels=2" in page and "accuracy" not in page
    assert "time_steps=60" in page and "pigeon" in page
    beat = wingbeat.evaluate(speed_mps=10, **solution.best, **solution.settings)
    assert "time_steps=60" in beat._repr_html_() and "<table>" in beat._repr_html_()
    svg = wingbeat.draw(speed_mps=10, **solution.best, phases=1)
    assert repr(svg) == f"<SVG drawing, {len(svg)} characters>" and svg._repr_svg_() == str(svg)


def test_an_infeasible_condition_says_why_in_globals_and_an_input_index_is_kept():
    pandas = pytest.importorskip("pandas")
    # At most 4 Hz the pigeon cannot hover, but can cruise at 15 m/s.
    speeds = pandas.Series([0.0, 15.0], index=["hover", "cruise"])
    many = wingbeat.solve(speed_mps=speeds, frequency_ceiling=4, levels=2, time_steps=60, strips=8)
    table = many.globals
    assert list(table.index) == ["hover", "cruise"]
    assert "the force balance cannot be met within the bounds: 32 starts failed" in table.loc["hover", "infeasible"]
    assert pandas.isna(table.loc["cruise", "infeasible"]) and table.loc["cruise", "power_w"] > 0
    assert "1 with an optimum" in repr(many) and "hover" in many._repr_html_()
    frame = wingbeat.evaluate(speed_mps=speeds, frequency_hz=5, elevation_amplitude_deg=40,
                              pronation_amplitude_deg=20, stroke_plane_deg=-10, extension_amplitude=1)
    assert list(frame.index) == ["hover", "cruise"]


def test_solve_reports_progress_like_run_sweep(monkeypatch):
    records = []
    wingbeat.solve(speed_mps=[8, 12], starts=[0, 9, 20], progress=records.append, **COARSE)
    assert records and records[-1]["last"] and records[-1]["finished"] == records[-1]["total"] == 6
    assert records[-1]["done"] + records[-1]["failed"] == 6
    assert [r["finished"] for r in records] == sorted(r["finished"] for r in records)
    import contextlib
    import io
    import sys
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    plain = io.StringIO()
    with contextlib.redirect_stderr(plain):
        wingbeat.solve(speed_mps=8, starts=[0, 9], progress=True, **COARSE)
    assert "solve: 2 of 2 jobs" in plain.getvalue(), plain.getvalue()


def test_every_option_is_in_the_signatures_and_docstrings_with_its_default():
    import inspect
    defaults = wingbeat._wingbeat.option_defaults()
    assert defaults["time_steps"] == 400 and defaults["levels"] == 3 and defaults["accuracy"] == 1e-10
    calls = {wingbeat.evaluate: {"model"}, wingbeat.trace: {"model"}, wingbeat.draw: {"model"},
             wingbeat.settings: {"model"}, wingbeat.solve: {"model", "problem", "solver"},
             wingbeat.Sweep: {"model", "problem", "solver"}, wingbeat.retry: {"solver"}}
    for call, sets in calls.items():
        parameters = inspect.signature(call).parameters
        doc = (call.__init__ if isinstance(call, type) else call).__doc__
        for key, option in wingbeat.OPTIONS.items():
            if option["set"] not in sets:
                assert key not in parameters, (call, key)
                continue
            assert key in parameters, (call, key)
            if parameters[key].kind == inspect.Parameter.KEYWORD_ONLY and key not in ("bird", "polar"):
                assert parameters[key].default == defaults[key], (call, key)
                assert f"``{key}`` (default {defaults[key]!r})" in doc, (call, key)
    # The defaults are the values a call that gives none uses.
    made = {k: v for k, v in wingbeat.settings().items() if k not in ("bird", "polar")}
    assert made == {k: defaults[k] for k in made}
