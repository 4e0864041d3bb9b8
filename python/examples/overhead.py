"""What a call of wingbeat.evaluate costs beyond the evaluation itself.

The same wingbeat at the default discretisation (N = 400, J = 32) and at the smallest (N = 4,
J = 1, whose evaluation costs about a microsecond): the second is almost all call overhead.

    python python/examples/overhead.py
"""

import time

import wingbeat

BEAT = dict(speed=13.6, frequency=5.1, elevation_amplitude=36, pronation_amplitude=20,
            stroke_plane=-10, extension_amplitude=1)


def per_call(calls, **model):
    wingbeat.evaluate(**BEAT, **model)
    best = float("inf")
    for _ in range(7):
        begin = time.perf_counter()
        for _ in range(calls):
            wingbeat.evaluate(**BEAT, **model)
        best = min(best, (time.perf_counter() - begin) / calls)
    return best * 1e6


full = per_call(2000)
tiny = per_call(20000, time_steps=4, strips=1)
print(f"evaluate at N = 400, J = 32: {full:.1f} us per call")
print(f"evaluate at N = 4, J = 1:    {tiny:.1f} us per call (about 1 us of it the evaluation)")
print(f"the call's overhead is about {tiny - 1:.1f} us, {100 * (tiny - 1) / full:.1f}% of an evaluation")
