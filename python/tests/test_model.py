"""evaluate, trace, Bird and Polar: the command line's numbers to the bit, and every refusal."""

import numpy as np
import pytest

import wingbeat

STIFF_WING = dict(
    speed=13.6,
    frequency=5.1,
    elevation_amplitude=36,
    pronation_amplitude=20,
    stroke_plane=-10,
    extension_amplitude=1,
)


def cli_args(beat, **model):
    """The command line's flags for `beat` and the model options."""
    args = []
    for key, value in {**beat, **model}.items():
        flag = {"wing_mass": "wing-mass", "sigma_max": "sigma-max"}.get(key, key.replace("_", "-"))
        args += [f"--{flag}", value]
    return args


@pytest.mark.parametrize(
    "model",
    [
        {},
        {"power": "distributed"},
        {"wing_mass": 0},
        {"induced": "iterated", "negative_work_factor": 0.3},
        {"sigma_max": 20, "time_steps": 100, "strips": 20},
        {"drag_scale": 2, "disc_area_scale": 1.5},
    ],
)
def test_evaluate_is_eval_json_to_the_bit(cli_json, model):
    ours = wingbeat.evaluate(**STIFF_WING, **model)
    theirs = cli_json("eval", *cli_args(STIFF_WING, **model))
    assert ours == theirs


def test_evaluate_takes_a_bird_and_a_polar_as_paths_or_objects(cli_json, tmp_path):
    bird_file = tmp_path / "kestrel.toml"
    bird_file.write_text(wingbeat.Bird.allometric_file(0.2, 0.7, 0.06, "kestrel"))
    polar_file = wingbeat.REPOSITORY_POLAR if hasattr(wingbeat, "REPOSITORY_POLAR") else None
    theirs = cli_json("eval", *cli_args(STIFF_WING), "--bird", bird_file)
    assert wingbeat.evaluate(**STIFF_WING, bird=bird_file) == theirs
    assert wingbeat.evaluate(**STIFF_WING, bird=str(bird_file)) == theirs
    assert wingbeat.evaluate(**STIFF_WING, bird=wingbeat.Bird.from_file(bird_file)) == theirs
    assert polar_file is None
    # The built-in pigeon and polar, as objects, are the defaults.
    assert wingbeat.evaluate(**STIFF_WING, bird=wingbeat.Bird.pigeon(), polar=wingbeat.Polar.default()) == wingbeat.evaluate(**STIFF_WING)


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


def test_trace_has_one_array_per_column_of_the_command_lines_trace(cli, tmp_path):
    columns = wingbeat.trace(**STIFF_WING, time_steps=100)
    assert tuple(columns) == wingbeat.TRACE_COLUMNS
    assert all(isinstance(v, np.ndarray) and v.shape == (100,) for v in columns.values())
    path = tmp_path / "beat.csv"
    cli("eval", *cli_args(STIFF_WING, time_steps=100), "--trace", path)
    table = np.genfromtxt(path, delimiter=",", names=True)
    for name in wingbeat.TRACE_COLUMNS:
        np.testing.assert_array_equal(columns[name], table[name], err_msg=name)
    # The profile dissipation is never negative.
    assert (columns["profile_power_w"] >= 0).all()


@pytest.mark.parametrize(
    "change, argument, allowed",
    [
        ({"speed": -3}, "speed", "0 to 100 m/s"),
        ({"climb": 95}, "climb", "-90 to 90 deg"),
        ({"frequency": 0}, "frequency", "0.1 to 100 Hz"),
        ({"elevation_amplitude": float("nan")}, "elevation_amplitude", "0 to 90 deg"),
        ({"pronation_amplitude": 200}, "pronation_amplitude", ""),
        ({"stroke_plane": -300}, "stroke_plane", ""),
        ({"extension_amplitude": 1.5}, "extension_amplitude", "0 to 1"),
        ({"wing_mass": -1}, "wing_mass", "kg"),
        ({"power": "torque"}, "power", "point"),
        ({"induced": "guessed"}, "induced", "required"),
        ({"time_steps": 2}, "time_steps", "4 to 100000"),
        ({"strips": 0.5}, "strips", "whole numbers"),
        ({"negative_work_factor": 2}, "negative_work_factor", "0 to 1"),
        ({"sigma_max": 100}, "sigma_max", "-90 to 90 deg"),
        ({"lift_scale": 0}, "lift_scale", "0.1 to 10"),
        ({"drag_scale": 20}, "drag_scale", "0.1 to 10"),
        ({"chord_scale": -1}, "chord_scale", "0.1 to 10"),
        ({"disc_area_scale": 0.01}, "disc_area_scale", "0.1 to 10"),
        ({"bird": "/nonexistent/bird.toml"}, "bird", "cannot read"),
        ({"polar": "/nonexistent/polar.csv"}, "polar", "cannot read"),
        ({"bird": 3}, "bird", "a path or a wingbeat.Bird"),
        ({"speed": "fast"}, "speed", "real number"),
    ],
)
def test_every_bad_value_raises_input_error_naming_its_argument(change, argument, allowed):
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.evaluate(**{**STIFF_WING, **change})
    message = str(refused.value)
    assert argument in message and allowed in message, message
    assert isinstance(refused.value, ValueError)


def test_the_refusal_is_the_command_lines_but_for_the_arguments_name(cli):
    out = cli("eval", *cli_args({**STIFF_WING, "speed": -3}), check=False)
    assert out.returncode == 2
    cli_message = out.stderr.strip().removeprefix("error: ")
    with pytest.raises(wingbeat.InputError) as refused:
        wingbeat.evaluate(**{**STIFF_WING, "speed": -3})
    assert str(refused.value) == cli_message.replace("--speed", "speed")


def test_birds_from_measurements_files_and_the_pigeon():
    pigeon = wingbeat.Bird.pigeon()
    assert pigeon.name.startswith("pigeon")
    numbers = pigeon.to_dict()
    assert numbers["body_mass_kg"] == 0.4 and numbers["wing_length_m"] == 0.32
    kestrel = wingbeat.Bird.allometric(0.2, 0.7, 0.06, "kestrel")
    assert kestrel.to_dict()["wing_length_m"] == 0.35
    assert "kestrel" in kestrel.to_toml()
    with pytest.raises(wingbeat.InputError, match="span") as refused:
        wingbeat.Bird.allometric(0.2, -0.7, 0.06, "kestrel")
    assert "greater than 0 and at most 20 m" in str(refused.value)
    with pytest.raises(wingbeat.InputError, match="nonexistent"):
        wingbeat.Bird.from_file("/nonexistent.toml")
