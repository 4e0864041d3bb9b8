"""What the Python package costs beyond the Rust library: 10,000 evaluations in one call.

Times `wingbeat.evaluate` over 10,000 wingbeats given as NumPy arrays (one thread), against a
plain Rust loop over the same wingbeats that builds the same fields but no Python objects
(`_wingbeat.rust_loop_seconds`), at the default discretisation and at the smallest (N = 4,
J = 1, where an evaluation costs about a microsecond and the call's own work shows). Best of
five of each.

    python python/examples/overhead.py
"""

import time

import numpy as np

import wingbeat
from wingbeat import _wingbeat
from wingbeat._common import _wingbeat_table

ROWS = 10_000
rng = np.random.default_rng(1)
BEATS = dict(
    speed_mps=rng.uniform(0, 30, ROWS),
    frequency_hz=rng.uniform(3, 10, ROWS),
    elevation_amplitude_deg=rng.uniform(20, 60, ROWS),
    pronation_amplitude_deg=rng.uniform(0, 40, ROWS),
    stroke_plane_deg=rng.uniform(-30, 30, ROWS),
    extension_amplitude=rng.uniform(0, 1, ROWS),
    climb_deg=np.zeros(ROWS),
)


def best_of(runs, work):
    best = float("inf")
    for _ in range(runs):
        begin = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - begin)
    return best


def compare(**model):
    packed, rows, _ = _wingbeat_table(BEATS)
    rust = min(_wingbeat.rust_loop_seconds(packed, rows, model) for _ in range(5))
    python = best_of(5, lambda: wingbeat.evaluate(**BEATS, threads=1, **model))
    return rust, python


for label, model in [("N = 400, J = 32", {}), ("N = 4, J = 1", dict(time_steps=4, strips=1))]:
    rust, python = compare(**model)
    print(f"{ROWS} evaluations at {label}: Rust loop {rust * 1e3:.1f} ms, "
          f"wingbeat.evaluate {python * 1e3:.1f} ms, ratio {python / rust:.3f}")

# One wingbeat of plain numbers per call, as scipy.optimize calls it: the call's cost beyond
# the Rust work of the same evaluation (the Rust loop's time per row).
ONE = {k: float(v[0]) for k, v in BEATS.items()}
for label, model in [("N = 400, J = 32", {}), ("N = 4, J = 1", dict(time_steps=4, strips=1))]:
    calls = 2000
    per_call = best_of(5, lambda: [wingbeat.evaluate(**ONE, **model) for _ in range(calls)]) / calls
    # The Rust work of this same wingbeat, `calls` times over.
    packed, rows, _ = _wingbeat_table({k: np.full(calls, v) for k, v in ONE.items()})
    per_row = min(_wingbeat.rust_loop_seconds(packed, rows, model) for _ in range(5)) / rows
    print(f"one scalar evaluate at {label}: {per_call * 1e6:.1f} us a call, of which "
          f"{(per_call - per_row) * 1e6:.1f} us beyond the Rust work ({per_row * 1e6:.1f} us)")
