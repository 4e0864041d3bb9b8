"""Fixtures: the `wingbeat` command to compare with, a quick sweep.

The package's own tests need nothing but the installed package. The tests that compare with the
command line use the program named by WINGBEAT_BIN, else this checkout's release build, and
build it (`cargo build --release --bin wingbeat`) where it is missing and cargo is at hand;
without either they are skipped, saying why.
"""

import json
import os
import pathlib
import shutil
import subprocess

import pytest

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]


def _command_line(config):
    """The `wingbeat` program, built if need be (in view, whatever pytest's -q or capture: the
    first build takes minutes); or the reason there is none."""
    named = os.environ.get("WINGBEAT_BIN")
    if named:
        return (named, None) if pathlib.Path(named).exists() else (None, f"WINGBEAT_BIN={named} does not exist")
    binary = REPOSITORY / "target" / "release" / "wingbeat"
    if not binary.exists():
        if shutil.which("cargo") is None or not (REPOSITORY / "Cargo.toml").exists():
            return None, "no wingbeat command: set WINGBEAT_BIN or install cargo to build it"
        capture = config.pluginmanager.getplugin("capturemanager")
        with capture.global_and_fixture_disabled():
            print("\nwingbeat's tests that compare with the command line build it first, once (a few "
                  "minutes; set WINGBEAT_BIN to use a built one): cargo build --release --bin wingbeat",
                  flush=True)
            built = subprocess.run(["cargo", "build", "--release", "--bin", "wingbeat"], cwd=REPOSITORY)
        if built.returncode != 0:
            return None, "cargo build --release --bin wingbeat failed (its output is above)"
    return str(binary), None


@pytest.fixture(scope="session")
def cli(pytestconfig):
    """Runs the `wingbeat` command and returns the completed process; a failure shows the
    command and its output."""
    binary, reason = _command_line(pytestconfig)
    if binary is None:
        pytest.skip(reason)

    def run(*args, check=True):
        out = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
        if check and out.returncode != 0:
            pytest.fail(f"wingbeat {' '.join(map(str, args))}: status {out.returncode}\n{out.stdout}\n{out.stderr}")
        return out

    return run


def _in_package_keys(value):
    """The command line's JSON in the package's keys: pairs as their components
    (`residual_n` as `residual_x_n`, `residual_z_n`) and every wingbeat with its asymmetry."""
    import wingbeat

    if isinstance(value, list):
        return [_in_package_keys(v) for v in value]
    if not isinstance(value, dict):
        return value
    out = {}
    for key, item in value.items():
        name, _, unit = key.rpartition("_")
        if isinstance(item, list) and len(item) == 2 and f"{name}_x_{unit}" in wingbeat.OUTPUT_KEYS:
            out[f"{name}_x_{unit}"], out[f"{name}_z_{unit}"] = item
        else:
            out[key] = _in_package_keys(item)
    if "frequency_hz" in out:
        for key, paper in wingbeat.PAPER_ASYMMETRY.items():
            out.setdefault(key, paper)
    return out


@pytest.fixture(scope="session")
def cli_json(cli):
    """`wingbeat ARGS --json` parsed, in the package's keys (`_in_package_keys`)."""
    return lambda *args: _in_package_keys(json.loads(cli(*args, "--json").stdout))


FAST = {
    "name": "fast",
    "description": "test sweep",
    "grid": {"speed_mps": [6, 14], "climb_deg": 0},
    "problem": {"levels": 2},
    "model": {"time_steps": 200, "strips": 16},
}


@pytest.fixture
def fast_sweep(tmp_path):
    """A quick sweep file (coarse numerics): 2 conditions x 32 starts; FAST is the same as a
    dict."""
    path = tmp_path / "fast.toml"
    path.write_text(
        'name = "fast"\ndescription = "test sweep"\n[grid]\nspeed_mps = [6, 14]\nclimb_deg = 0\n'
        "[problem]\nlevels = 2\n[model]\ntime_steps = 200\nstrips = 16\n"
    )
    return path
