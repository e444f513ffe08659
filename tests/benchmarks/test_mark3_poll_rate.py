"""Polling all six motors over the emulated 9600-baud Mark III line, against the line-rate bound.

One poll of a motor is `m?` + CR out and one byte back: 4 characters. At 9600
baud 7E2 a character takes 11 / 9600 s (about 1.15 ms), so polling all six
motors can go no faster than once per 24 x 1.15 ms = 27.5 ms. The goal is at
least 90 % of that bound, on the simulator's real clock (it emulates the
line's timing).
"""

import time

from rhino.controller import open_controller
from rhino.sim import forget_simulator
from rhino.sim.link import char_time_s

CHARS_PER_POLL = 6 * (3 + 1)
SWEEPS_PER_WINDOW = 5
WINDOWS = 4  # the best window is the figure: noise on a shared machine only adds time


def test_polling_rate_against_the_line_bound(benchmark, config, report):
    controller = open_controller("rhinosim://?clock=real", "mark3", config)
    results = []

    def sweep_all_motors():
        for _ in range(WINDOWS):
            start = time.perf_counter()
            for _ in range(SWEEPS_PER_WINDOW):
                controller.poll_steps()
            results.append((time.perf_counter() - start) / SWEEPS_PER_WINDOW)

    try:
        benchmark.pedantic(sweep_all_motors, rounds=3, iterations=1, warmup_rounds=0)
    finally:
        controller.close()
        forget_simulator(controller.simulator.name)
    bound_s = CHARS_PER_POLL * char_time_s(9600, 7, "E", 2)
    achieved_s = min(results)
    fraction = bound_s / achieved_s
    benchmark.extra_info.update(
        {"bound_polls_per_s": 1 / bound_s, "achieved_polls_per_s": 1 / achieved_s, "fraction_of_bound": fraction}
    )
    report(f"six-motor polls: {1 / achieved_s:.2f}/s achieved, bound {1 / bound_s:.2f}/s: {fraction:.1%} of the line rate")
    assert fraction <= 1.0 + 1e-3, "faster than the line allows: the emulation lost its timing"
    if benchmark.disabled:  # make test's pass (one sweep, beside the other tests): no speed verdict
        return
    assert fraction >= 0.90, f"polling reached {fraction:.1%} of the line-rate bound (goal 90 %)"
