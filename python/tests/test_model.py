"""evaluate, trace, draw, Bird and Polar: one vocabulary, arrays, the command line's numbers to
the bit, and every refusal."""

import pathlib
import re
import warnings

import numpy as np
import pytest

import wingbeat

REPO = pathlib.Path(__file__).resolve().parents[2]

STIFF_WING = dict(
    speed_mps=13.6,
    frequency_hz=5.1,
    elevation_amplitude_deg=36,
    pronation_amplitude_deg=20,
    stroke_plane_deg=-10,
    extension_amplitude=1,
)
BARE = {new: old for old, new in wingbeat.DEPRECATED_NAMES.items()}


def cli_args(beat, **model):
    """The command line's flags for `beat` and the model options."""
    args = []
    for key, value in {**beat, **model}.items():
        if key in wingbeat.OPTIONS:
            flag = wingbeat.OPTIONS[key]["flag"]
        elif key in wingbeat.ASYMMETRY:
            flag = "--" + key.removesuffix("_deg").replace("_", "-")
        else:
            flag = "--" + BARE.get(key, key).replace("_", "-")
        args += [flag, value]
    return args


@pytest.mark.parametrize(
    "model",
    [
        {},
        {"power": "distributed"},
        {"wing_mass_kg": 0},
        {"induced": "iterated", "negative_work_factor": 0.3},
        {"sigma_max_deg": 20, "time_steps": 100, "strips": 20},
        {"drag_scale": 2, "disc_area_scale": 1.5},
    ],
)
def test_evaluate_is_eval_json_to_the_bit(cli_json, model):
    ours = wingbeat.evaluate(**STIFF_WING, **model)
    theirs = cli_json("eval", *cli_args(STIFF_WING, **model))
    assert ours == theirs


def test_a_result_feeds_back_with_no_renaming():
    first = wingbeat.evaluate(**STIFF_WING)
    again = wingbeat.evaluate(speed_mps=first["speed_mps"], **{k: first[k] for k in wingbeat.KINEMATICS})
    assert again == first
    # Re-priced under another model option, with the same keys.
    distributed = wingbeat.evaluate(**{k: first[k] for k in ("speed_mps", *wingbeat.KINEMATICS)}, power="distributed")
    assert distributed["power_mode"] == "distributed" and distributed["power_w"] != first["power_w"]


def test_the_old_names_still_work_with_a_deprecation_warning():
    old = dict(speed=13.6, frequency=5.1, elevation_amplitude=36, pronation_amplitude=20, stroke_plane=-10,
               extension_amplitude=1, wing_mass=0.02)
    with pytest.warns(DeprecationWarning, match="`speed` is now `speed_mps`"):
        result = wingbeat.evaluate(**old)
    assert result == wingbeat.evaluate(**STIFF_WING, wing_mass_kg=0.02)
    with pytest.raises(wingbeat.InputError, match="give speed_mps or speed, not both"):
        wingbeat.evaluate(**STIFF_WING, speed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wingbeat.evaluate(**STIFF_WING)  # the current names warn of nothing


# What each call takes of the previous release's names: evaluate, trace and draw every name of a
# wingbeat and the wing mass; solve and Sweep the condition's names and the options.
_WINGBEAT_NAMES = set(STIFF_WING) | {"climb_deg", "wing_mass_kg"}
_CONDITION_NAMES = {"speed_mps", "climb_deg", "wing_mass_kg", "sigma_max_deg"}
OLD_NAME_CALLS = [
    (call, old)
    for old, new in sorted(wingbeat.DEPRECATED_NAMES.items())
    for call in ("evaluate", "trace", "draw", "solve", "Sweep")
    if new in (_WINGBEAT_NAMES if call in ("evaluate", "trace", "draw") else _CONDITION_NAMES)
]


def test_every_old_name_is_tried_by_some_call():
    assert {old for _, old in OLD_NAME_CALLS} == set(wingbeat.DEPRECATED_NAMES)


@pytest.mark.parametrize("call,old", OLD_NAME_CALLS)
def test_each_old_name_alone_works_with_its_warning(call, old):
    new = wingbeat.DEPRECATED_NAMES[old]
    value = {"climb_deg": 2.5, "wing_mass_kg": 0.02, "sigma_max_deg": 20}.get(new, STIFF_WING.get(new))
    current = {
        "solve": {"speed_mps": 13.6, "levels": 1},
        "Sweep": {"speed_mps": [13.6]},
    }.get(call, dict(STIFF_WING))
    current.pop(new, None)
    run = {
        "evaluate": lambda **k: wingbeat.evaluate(**k),
        "trace": lambda **k: wingbeat.trace(**k, time_steps=20),
        "draw": lambda **k: wingbeat.draw(**k, phases=1),
        "solve": lambda **k: wingbeat.solve(**k, time_steps=40, strips=8),
        "Sweep": lambda **k: wingbeat.Sweep("old-names", **k).to_dict(),
    }[call]
    with pytest.warns(DeprecationWarning, match=f"`{old}` is now `{new}`"):
        by_old = run(**current, **{old: value})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        by_new = run(**current, **{new: value})
    if call == "trace":
        assert {k: list(by_old[k]) for k in by_old.keys()} == {k: list(by_new[k]) for k in by_new.keys()}
    else:
        assert by_old == by_new


def test_results_carry_their_settings_and_the_version():
    result = wingbeat.evaluate(**STIFF_WING, time_steps=100)
    assert result.version == wingbeat.__version__ and wingbeat.__version__
    assert result.settings["time_steps"] == 100 and result.settings["strips"] == 32
    assert result.settings["bird"] == wingbeat.Bird.pigeon() and result.settings["polar"] is None
    assert result.settings == wingbeat.settings(time_steps=100)
    model_keys = {k for k, o in wingbeat.OPTIONS.items() if o["set"] == "model"}
    assert set(result.settings) == model_keys


def test_arrays_broadcast_into_a_table_computed_in_rust_to_the_bit():
    pandas = pytest.importorskip("pandas")
    speeds = np.array([0.0, 6.0, 13.6, 20.0])
    frame = wingbeat.evaluate(**{**STIFF_WING, "speed_mps": speeds, "stroke_plane_deg": pandas.Series([-10, -5, 0, 5])})
    assert isinstance(frame, pandas.DataFrame) and len(frame) == 4
    for i, row in frame.iterrows():
        one = wingbeat.evaluate(**{**STIFF_WING, "speed_mps": speeds[i], "stroke_plane_deg": [-10, -5, 0, 5][i]})
        assert row.to_dict() == one, "a table's row and a scalar result have the same keys and values"
        assert row["power_mode"] == "point"
    assert frame.attrs["version"] == wingbeat.__version__
    # Threads change nothing but the time.
    single = wingbeat.evaluate(**{**STIFF_WING, "speed_mps": speeds}, threads=1)
    assert list(single["power_w"]) == list(wingbeat.evaluate(**{**STIFF_WING, "speed_mps": speeds})["power_w"])


def test_arrays_without_pandas_give_a_dict_of_arrays(monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "pandas", None)
    table = wingbeat.evaluate(**{**STIFF_WING, "frequency_hz": np.linspace(4, 8, 5)})
    assert isinstance(table, dict) and isinstance(table["power_w"], np.ndarray)
    assert table["power_w"].shape == (5,) and list(table["frequency_hz"]) == list(np.linspace(4, 8, 5))
    assert table.settings["power"] == "point"


def test_a_bad_row_of_an_array_is_named():
    with pytest.raises(wingbeat.InputError, match="row 2") as refused:
        wingbeat.evaluate(**{**STIFF_WING, "speed_mps": [5, 10, -1]})
    assert "speed_mps" in str(refused.value)
    with pytest.raises(wingbeat.InputError, match="shape"):
        wingbeat.evaluate(**{**STIFF_WING, "speed_mps": [5, 10, 3], "frequency_hz": [4, 5]})
    with pytest.raises(wingbeat.InputError, match="missing frequency_hz"):
        wingbeat.evaluate(speed_mps=10)


def test_evaluate_takes_a_bird_and_a_polar_as_paths_or_objects(cli_json, tmp_path):
    bird_file = tmp_path / "kestrel.toml"
    bird_file.write_text(wingbeat.Bird.allometric_file(0.2, 0.7, 0.06, "kestrel"))
    theirs = cli_json("eval", *cli_args(STIFF_WING), "--bird", bird_file)
    assert wingbeat.evaluate(**STIFF_WING, bird=bird_file) == theirs
    assert wingbeat.evaluate(**STIFF_WING, bird=str(bird_file)) == theirs
    assert wingbeat.evaluate(**STIFF_WING, bird=wingbeat.Bird.from_file(bird_file)) == theirs
    # The built-in pigeon and polar, as objects, are the defaults.
    default = wingbeat.evaluate(**STIFF_WING, bird=wingbeat.Bird.pigeon(), polar=wingbeat.Polar.default())
    assert default == wingbeat.evaluate(**STIFF_WING)


def test_a_polar_file_gives_the_command_lines_numbers(cli_json, tmp_path):
    rows = ["reynolds,alpha_deg,cl,cd"]
    for re in (1e5, 2e5):
        for a in range(-18, 15):
            r = np.radians(a)
            rows.append(f"{re},{a},{0.3 + 5.5 * r},{0.02 + 0.5 * r * r}")
    path = tmp_path / "section.csv"
    path.write_text("\n".join(rows) + "\n")
    polar = wingbeat.Polar.from_csv(path)
    theirs = cli_json("eval", *cli_args(STIFF_WING), "--polar", path)
    assert wingbeat.evaluate(**STIFF_WING, polar=polar) == theirs
    cl, cd = polar.coefficients(0.0, 1.5e5)
    assert abs(cl - 0.3) < 1e-12 and abs(cd - 0.02) < 1e-12


def test_the_high_angle_model_is_set_by_the_polar_file_or_by_keywords(cli_json):
    path = REPO / "data" / "polar-naca6409-pigeon-wing.csv"
    polar = wingbeat.Polar.from_csv(path)
    assert polar.high_angle == {
        "lift_peak": 1.64, "lift_peak_deg": 43.0, "drag_0": 0.17, "drag_45": 0.469, "drag_90": 1.365,
    }
    assert wingbeat.Polar.default().high_angle["drag_45"] == 1.135
    cl, cd = polar.coefficients(46.0, 1.2e5)
    assert abs(cl / cd - 3.33) < 0.034
    theirs = cli_json("eval", *cli_args(STIFF_WING), "--polar", path)
    assert wingbeat.evaluate(**STIFF_WING, polar=polar) == theirs
    by_keywords = wingbeat.evaluate(
        **STIFF_WING, high_angle_lift_peak_deg=43, high_angle_drag_0=0.17, high_angle_drag_45=0.469,
        high_angle_drag_90=1.365,
    )
    assert by_keywords["power_w"] == theirs["power_w"]
    with pytest.raises(wingbeat.InputError, match="high_angle_drag_45.*at least 0"):
        wingbeat.evaluate(**STIFF_WING, high_angle_drag_45=0.1, high_angle_drag_0=0.0)


def test_trace_is_the_command_lines_trace(cli, tmp_path):
    frame = wingbeat.trace(**STIFF_WING, time_steps=100)
    assert tuple(frame.keys()) == wingbeat.TRACE_COLUMNS
    assert len(frame["phase"]) == 100
    path = tmp_path / "beat.csv"
    cli("eval", *cli_args(STIFF_WING, time_steps=100), "--trace", path)
    table = np.genfromtxt(path, delimiter=",", names=True)
    for name in wingbeat.TRACE_COLUMNS:
        np.testing.assert_array_equal(np.asarray(frame[name]), table[name], err_msg=name)
    # The profile dissipation is never negative.
    assert (np.asarray(frame["profile_power_w"]) >= 0).all()


def test_traces_of_many_wingbeats_are_one_long_table():
    frames = wingbeat.trace(**{**STIFF_WING, "speed_mps": [6, 13.6]}, time_steps=50)
    assert list(frames.keys())[0] == "wingbeat" and len(frames["wingbeat"]) == 100
    second = np.asarray(frames["wingbeat"]) == 1
    one = wingbeat.trace(**STIFF_WING, time_steps=50)
    np.testing.assert_array_equal(np.asarray(frames["elevation_deg"])[second], np.asarray(one["elevation_deg"]))


@pytest.mark.parametrize(
    "change, argument, allowed",
    [
        ({"speed_mps": -3}, "speed_mps", "0 to 100 m/s"),
        ({"climb_deg": 95}, "climb_deg", "-90 to 90 deg"),
        ({"frequency_hz": 0}, "frequency_hz", "0.1 to 100 Hz"),
        ({"elevation_amplitude_deg": float("nan")}, "elevation_amplitude_deg", "0 to 90 deg"),
        ({"pronation_amplitude_deg": 200}, "pronation_amplitude_deg", ""),
        ({"stroke_plane_deg": -300}, "stroke_plane_deg", ""),
        ({"extension_amplitude": 1.5}, "extension_amplitude", "0 to 1"),
        ({"wing_mass_kg": -1}, "wing_mass_kg", "kg"),
        ({"power": "torque"}, "power", "point"),
        ({"induced": "guessed"}, "induced", "required"),
        ({"time_steps": 2}, "time_steps", "4 to 100000"),
        ({"strips": 0.5}, "strips", ""),
        ({"negative_work_factor": 2}, "negative_work_factor", "0 to 1"),
        ({"sigma_max_deg": 100}, "sigma_max_deg", "-90 to 90 deg"),
        ({"lift_scale": 0}, "lift_scale", "0.1 to 10"),
        ({"drag_scale": 20}, "drag_scale", "0.1 to 10"),
        ({"chord_scale": -1}, "chord_scale", "0.1 to 10"),
        ({"disc_area_scale": 0.01}, "disc_area_scale", "0.1 to 10"),
        ({"bird": "/nonexistent/bird.toml"}, "bird", "nonexistent"),
        ({"polar": "/nonexistent/polar.csv"}, "polar", "nonexistent"),
        ({"bird": 3}, "bird", "a path or a wingbeat.Bird"),
        ({"speed_mps": "fast"}, "speed_mps", ""),
        ({"colour": 3}, "colour", "unknown keyword"),
        ({"levles": 2}, "levles", "unknown keyword"),
    ],
)
def test_every_bad_value_raises_input_error_naming_its_argument(change, argument, allowed):
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.evaluate(**{**STIFF_WING, **change})
    message = str(refused.value)
    assert argument in message and allowed in message, message
    assert isinstance(refused.value, ValueError) and isinstance(refused.value, wingbeat.Error)


def test_the_refusal_is_the_command_lines_but_for_the_arguments_name(cli):
    out = cli("eval", *cli_args({**STIFF_WING, "speed_mps": -3}), check=False)
    assert out.returncode == 2
    cli_message = out.stderr.strip().removeprefix("error: ")
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.evaluate(**{**STIFF_WING, "speed_mps": -3})
    assert str(refused.value) == cli_message.replace("--speed", "speed_mps")


def test_birds_from_numbers_files_and_the_pigeon():
    pigeon = wingbeat.Bird.pigeon()
    assert pigeon.name.startswith("pigeon")
    numbers = pigeon.to_dict()
    assert numbers["body_mass_kg"] == 0.4 and numbers["wing_length_m"] == 0.32
    assert wingbeat.Bird(**numbers) == pigeon == wingbeat.Bird.from_dict(numbers)
    heavier = pigeon.replace(body_mass_kg=0.45)
    assert heavier.to_dict()["body_mass_kg"] == 0.45 and heavier != pigeon
    assert wingbeat.evaluate(**STIFF_WING, bird=heavier)["power_w"] != wingbeat.evaluate(**STIFF_WING)["power_w"]
    with pytest.raises(wingbeat.InputError, match="body_mass_kg") as refused:
        pigeon.replace(body_mass_kg=-1)
    # Named by the call and the key, with no line of a TOML text the user never wrote.
    assert "Bird.replace" in str(refused.value) and refused.value.line is None
    assert refused.value.key == "body_mass_kg" and not re.search(r"\):\d+:", str(refused.value))
    with pytest.raises(wingbeat.InputError, match="colour"):
        wingbeat.Bird(**numbers, colour="grey")
    kestrel = wingbeat.Bird.allometric(0.2, 0.7, 0.06, "kestrel")
    assert kestrel.to_dict()["wing_length_m"] == 0.35
    assert "kestrel" in kestrel.to_toml()
    with pytest.raises(wingbeat.InputError, match="span") as refused:
        wingbeat.Bird.allometric(0.2, -0.7, 0.06, "kestrel")
    assert "greater than 0 and at most 20 m" in str(refused.value)
    # The measurements by their keys, with units; the old names still work, with a warning.
    by_keys = wingbeat.Bird.allometric(body_mass_kg=0.2, wing_span_m=0.7, wing_area_m2=0.06, name="kestrel")
    assert by_keys == kestrel
    with pytest.warns(DeprecationWarning, match="`span` is now `wing_span_m`"):
        assert wingbeat.Bird.allometric(mass=0.2, span=0.7, area=0.06, name="kestrel") == kestrel
    with pytest.raises(wingbeat.InputError, match="did you mean `wing_span_m`"):
        wingbeat.Bird.allometric(0.2, wing_spam_m=0.7, wing_area_m2=0.06, name="kestrel")
    with pytest.raises(wingbeat.InputError, match="needs wing_area_m2"):
        wingbeat.Bird.allometric(0.2, 0.7, name="kestrel")
    # A changed bird is visible in its repr and in a result's settings.
    dragged = pigeon.replace(body_drag_coefficient=0.4)
    assert dragged.name == pigeon.name and dragged.hash != pigeon.hash and len(pigeon.hash) == 12
    assert dragged.hash in repr(dragged)
    assert wingbeat.evaluate(**STIFF_WING, bird=dragged).settings["bird"] != wingbeat.evaluate(**STIFF_WING).settings["bird"]
    with pytest.raises(wingbeat.InputError, match="nonexistent"):
        wingbeat.Bird.from_file("/nonexistent.toml")


def test_draw_is_the_command_lines_drawing_and_shows_in_jupyter(cli, tmp_path):
    svg = wingbeat.draw(**STIFF_WING, phases=4)
    assert isinstance(svg, str) and svg._repr_svg_() == svg and svg.startswith("<svg")
    out = tmp_path / "beat.svg"
    cli("draw", *cli_args(STIFF_WING), "--phases", 4, "--out", out)
    assert out.read_text() == svg
    with pytest.raises(wingbeat.InputError, match="phases"):
        wingbeat.draw(**STIFF_WING, phases=0)


ASYMMETRIC = dict(elevation_offset_deg=8, pronation_offset_deg=-5, downstroke_share=0.42)


@pytest.mark.parametrize("model", [{}, {"power": "distributed"}])
def test_the_asymmetry_is_taken_by_keyword_as_eval_takes_its_flags(cli_json, model):
    # The paper's values where not given; given, the command line's numbers to the bit, and the
    # result carries the asymmetry's keys whatever their values.
    assert wingbeat.PAPER_ASYMMETRY == dict(elevation_offset_deg=0, pronation_offset_deg=0, downstroke_share=0.5)
    paper = wingbeat.evaluate(**STIFF_WING, **model)
    assert {k: paper[k] for k in wingbeat.ASYMMETRY} == wingbeat.PAPER_ASYMMETRY
    assert wingbeat.evaluate(**STIFF_WING, **wingbeat.PAPER_ASYMMETRY, **model) == paper
    ours = wingbeat.evaluate(**STIFF_WING, **ASYMMETRIC, **model)
    assert ours == cli_json("eval", *cli_args({**STIFF_WING, **ASYMMETRIC}, **model))
    assert {k: ours[k] for k in wingbeat.ASYMMETRY} == ASYMMETRIC
    assert ours["power_w"] != paper["power_w"]
    share_only = wingbeat.evaluate(**STIFF_WING, downstroke_share=0.6, **model)
    assert {k: share_only[k] for k in wingbeat.ASYMMETRY} == {**wingbeat.PAPER_ASYMMETRY, "downstroke_share": 0.6}


def test_an_array_of_asymmetries_is_a_table_of_the_scalar_results():
    shares = np.array([0.4, 0.5, 0.6])
    table = wingbeat.evaluate(**STIFF_WING, downstroke_share=shares, elevation_offset_deg=[0, 5, 10])
    # Every row has every asymmetry column, whatever the values.
    assert list(table["downstroke_share"]) == list(shares)
    assert list(table["pronation_offset_deg"]) == [0, 0, 0]
    for i, share in enumerate(shares):
        one = wingbeat.evaluate(**STIFF_WING, downstroke_share=share, elevation_offset_deg=5 * i)
        assert table["power_w"][i] == one["power_w"]
    assert list(wingbeat.evaluate(**{**STIFF_WING, "speed_mps": [6, 13.6]})["downstroke_share"]) == [0.5, 0.5]
    with pytest.raises(wingbeat.InputError, match="downstroke_share") as refused:
        wingbeat.evaluate(**STIFF_WING, downstroke_share=[0.5, 0.95])
    assert "row 1" in str(refused.value) and "0.1 to 0.9" in str(refused.value)
    with pytest.raises(wingbeat.InputError, match="elevation_offset_deg") as refused:
        wingbeat.evaluate(**STIFF_WING, elevation_offset_deg=120)
    assert "-90 to 90 deg" in str(refused.value)


def test_the_trace_and_the_drawing_follow_the_asymmetry(cli, tmp_path):
    frame = wingbeat.trace(**STIFF_WING, **ASYMMETRIC, time_steps=100)
    path = tmp_path / "beat.csv"
    cli("eval", *cli_args({**STIFF_WING, **ASYMMETRIC}, time_steps=100), "--trace", path)
    table = np.genfromtxt(path, delimiter=",", names=True)
    for name in wingbeat.TRACE_COLUMNS:
        np.testing.assert_array_equal(np.asarray(frame[name]), table[name], err_msg=name)
    elevation = np.asarray(frame["elevation_deg"])
    assert abs((elevation.max() + elevation.min()) / 2 - 8) < 1e-6
    svg = wingbeat.draw(**STIFF_WING, **ASYMMETRIC, phases=4)
    out = tmp_path / "beat.svg"
    cli("draw", *cli_args({**STIFF_WING, **ASYMMETRIC}), "--phases", 4, "--out", out)
    assert out.read_text() == svg and "Φ0 8.0°" in svg


def test_errors_carry_what_they_name_as_attributes(tmp_path):
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.evaluate(**{**STIFF_WING, "speed_mps": -3})
    error = refused.value
    assert (error.key, error.source, error.line, error.path) == ("speed_mps", None, None, None)
    bird = tmp_path / "bird.toml"
    text = wingbeat.Bird.pigeon().to_toml().splitlines()
    line = next(i for i, t in enumerate(text) if t.startswith("body_mass_kg"))
    text[line] = "body_mass_kg = -1"
    bird.write_text("\n".join(text) + "\n")
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.Bird.from_file(str(bird))
    error = refused.value
    assert error.key == "body_mass_kg" and error.source == str(bird), (error.key, error.source)
    assert error.line == line + 1, (error.line, line)
    db = tmp_path / "empty.db"
    tiny = {"name": "tiny", "grid": {"speed_mps": [10], "climb_deg": 0}, "problem": {"levels": 1}}
    wingbeat.run_sweep(tiny, db, progress=False)
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.status(db, "absent")
    error = refused.value
    assert error.sweep == "absent" and error.path and "empty.db" in error.path, vars(error)


def test_the_typed_keywords_are_every_option():
    from wingbeat import _options

    typed = {**_options.ModelOptions.__annotations__, **_options.ProblemOptions.__annotations__,
             **_options.SolverOptions.__annotations__}
    assert set(typed) == set(wingbeat.OPTIONS)
    for key, option in wingbeat.OPTIONS.items():
        assert key in getattr(_options, option["set"].capitalize() + "Options").__annotations__, key
