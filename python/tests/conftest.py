"""Fixtures: the repository, the `wingbeat` command to compare with, a scratch directory."""

import json
import os
import pathlib
import subprocess

import pytest

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """Runs the `wingbeat` command (WINGBEAT_BIN, else the release build of this checkout) and
    returns its stdout; a failure shows the command and its output."""
    binary = os.environ.get("WINGBEAT_BIN", str(REPOSITORY / "target" / "release" / "wingbeat"))
    if not pathlib.Path(binary).exists():
        pytest.fail(f"no wingbeat command at {binary}: build it (cargo build --release) or set WINGBEAT_BIN")

    def run(*args, check=True):
        out = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
        if check and out.returncode != 0:
            pytest.fail(f"wingbeat {' '.join(map(str, args))}: status {out.returncode}\n{out.stdout}\n{out.stderr}")
        return out

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """`wingbeat ARGS --json` parsed."""
    return lambda *args: json.loads(cli(*args, "--json").stdout)


@pytest.fixture
def fast_sweep(tmp_path):
    """A quick sweep file (coarse numerics): 2 conditions x 32 starts."""
    path = tmp_path / "fast.toml"
    path.write_text(
        'name = "fast"\ndescription = "test sweep"\n[grid]\nspeed_mps = [6, 14]\nclimb_deg = 0\n'
        "[problem]\nlevels = 2\n[model]\ntime_steps = 200\nstrips = 16\n"
    )
    return path
