"""Every option's keyword, typed: the model's, the problem's and the solver's options as
``TypedDict`` classes, which the package's functions take as ``**options``.

Generated from src/options.rs by the tests; do not edit (``WINGBEAT_WRITE_DOCS=1 cargo test
--release --test integration options`` writes it).
"""

from __future__ import annotations

import os
from typing import Literal, Mapping, Tuple, TypedDict, Union

from ._wingbeat import Bird, Polar


class ModelOptions(TypedDict, total=False):
    """The model's options (``wingbeat.OPTIONS`` whose ``set`` is ``model``)."""

    #: The bird file (TOML; docs/bird-file.md), relative to the sweep file; the built-in
    #: pigeon when not given.
    bird: Union[str, os.PathLike[str], Bird]

    #: The polar file (CSV `reynolds,alpha_deg,cl,cd`), relative to the sweep file; the
    #: built-in NACA 6409 table when not given.
    polar: Union[str, os.PathLike[str], Polar]

    #: Wing mass override, kg (0 is the paper's massless case); the bird's when not given.
    wing_mass_kg: float

    #: How power is formed: `point` (the paper's) or `distributed` (each strip's work at
    #: its own velocity; docs/model.md sections 7 and 11).
    power: Literal["point", "distributed"]

    #: How the induced velocity is found: `required` (from the required force) or
    #: `iterated` (from the wings' own mean force, the paper's procedure).
    induced: Literal["required", "iterated"]

    #: What the wake charges: `mean` (the paper's disc of the mean force),
    #: `time-resolved` (also the induced power of the force's change over the beat),
    #: `lifting-line` (in forward flight each instant's induced velocity through the wings'
    #: projected span, in the strips' angles) or `periodic` (in forward flight the steady
    #: wing's induced velocity times Klein Heerenbrink et al.'s fitted factor of the reduced
    #: frequency, in the strips' angles; docs/model.md section 5).
    wake: Literal["mean", "time-resolved", "lifting-line", "periodic"]

    #: Time points per wingbeat N (400).
    time_steps: int

    #: Blade-element strips per wing J (32).
    strips: int

    #: Cost of negative work relative to positive work, 0 to 1 (1).
    negative_work_factor: float

    #: Share of the negative work stored elastically and returned as positive work, 0 to 1
    #: (0, the paper's; docs/model.md section 7).
    elastic_storage: float

    #: Share of the net work stored elastically and returned, up to the negative work,
    #: 0 to 1 (0; Tobalske & Biewener 2008 measure 0.06 to 0.10; not with elastic_storage).
    elastic_storage_net: float

    #: Hand-wing circumduction at full flexion, degrees (0).
    sigma_max_deg: float

    #: Multiplies the polar's tabulated lift coefficients (1; docs/model.md section 10).
    lift_scale: float

    #: Multiplies the polar's tabulated drag coefficients (1).
    drag_scale: float

    #: Multiplies every chord of the planform (1; the wing length is unchanged).
    chord_scale: float

    #: Multiplies the actuator disc's area (1).
    disc_area_scale: float

    #: The high-angle model's lift peak, 0.5 to 3 (the polar file's, else the paper's 1.64;
    #: docs/model.md section 4).
    high_angle_lift_peak: float

    #: The angle of the high-angle lift peak, 30 to 60 degrees (the paper's 45).
    high_angle_lift_peak_deg: float

    #: The high-angle drag at 0 and 180 degrees, 0 to 4 (the paper's 0.085).
    high_angle_drag_0: float

    #: The high-angle drag at 45 degrees, 0 to 4 (the paper's 1.135).
    high_angle_drag_45: float

    #: The high-angle drag at 90 degrees, 0 to 4 (the paper's 2.185).
    high_angle_drag_90: float


class ProblemOptions(TypedDict, total=False):
    """The problem's options (``wingbeat.OPTIONS`` whose ``set`` is ``problem``)."""

    #: Start levels per free variable, 1 to 9 (3: the paper's 3⁵ = 243 starts).
    levels: int

    #: How the starts fill the box: `grid` (the `levels` grid, the paper's), `sobol` (a
    #: seeded space-filling design of `sobol_starts` points) or, in a sweep,
    #: `continuation` (the coarse lattice by the grid, or by the Sobol design where
    #: `sobol_starts` is given; every finer condition from its solved neighbours' optima;
    #: docs/optimiser.md, "Continuation").
    start_design: Literal["grid", "sobol", "continuation"]

    #: The Sobol design's number of starts, 1 to 65536 (243 when not given).
    sobol_starts: int

    #: The Sobol design's scramble seed, 0 to 4294967295 (0 when not given).
    sobol_seed: int

    #: The continuation's coarse lattice: every k-th point along each axis and the last,
    #: a power of two, 1 to 1024 (8 when not given).
    continuation_stride: int

    #: The continuation's seeds: at most this many distinct optima of a condition's solved
    #: neighbours, 1 to 64 (4 when not given).
    continuation_seeds: int

    #: The continuation's space-filling starts beside the seeds, 0 to 1024 (4 when not
    #: given).
    continuation_space_filling: int

    #: The continuation's space-filling starts at a mode switch, where the neighbours
    #: disagree, 0 to 1024 (32 when not given).
    continuation_switch_space_filling: int

    #: The frequency's upper bound, Hz, or `none` (40 Hz, far above any solution: the
    #: paper's unbounded hover).
    frequency_ceiling: Union[float, Literal["none"]]

    #: Impose the wing-intersection constraint (no hand strip crosses the body's
    #: mid-plane).
    intersection: bool

    #: A variable's bounds, user units: `frequency_hz=3:9.4` (repeatable; a sweep file's
    #: `bounds = { frequency_hz = [3, 9.4] }`); bounds free an asymmetry variable
    #: (`elevation_offset_deg`, `pronation_offset_deg`, `downstroke_share`), fixed at the
    #: paper's 0, 0 and 0.5 otherwise.
    bounds: Mapping[str, Tuple[float, float]]

    #: A variable fixed at a value, user units: `extension_amplitude=0.25` (repeatable; a
    #: sweep file's `fix = { extension_amplitude = 0.25 }`); it leaves the problem.
    fix: Mapping[str, float]


class SolverOptions(TypedDict, total=False):
    """The solver's options (``wingbeat.OPTIONS`` whose ``set`` is ``solver``)."""

    #: SLSQP's accuracy, 1e-14 to 1e-2 (1e-10; docs/optimiser.md).
    accuracy: float

    #: Most model evaluations per run, 1 to 100000 (400).
    max_evaluations: int

    #: Further runs for a start that fails, 0 to 10 (5).
    restarts: int


class Options(ModelOptions, ProblemOptions, SolverOptions, total=False):
    """Every option."""
