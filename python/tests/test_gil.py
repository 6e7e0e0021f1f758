"""The GIL is released while dicycle computes: a Python thread keeps counting during a
long sweep and a long ensemble."""

from __future__ import annotations

import threading
import time

import numpy as np

import dicycle


def ticks_during(work) -> tuple[int, float]:
    """Runs ``work`` while a thread counts; returns the ticks in the middle 80 % of
    the call and the call's duration."""
    stamps: list[float] = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)
    t0 = time.perf_counter()
    work()
    t1 = time.perf_counter()
    stop.set()
    t.join()
    lo, hi = t0 + 0.1 * (t1 - t0), t1 - 0.1 * (t1 - t0)
    return sum(lo <= s <= hi for s in stamps), t1 - t0


def test_a_sweep_releases_the_gil():
    def work():
        dicycle.sweep("studies/table5-iteration1.toml", model="nonlinear",
                      vary={"initial.theta": "0.10:0.30:0.002", "input.force": "250:310:0.5"})

    ticks, took = ticks_during(work)
    assert took > 0.2, "too short to tell"
    # A held GIL would leave the thread no tick at all inside the call.
    assert ticks >= 20, (ticks, took)


def test_an_ensemble_releases_the_gil():
    # Grown until the call is long enough to tell: its speed depends on the machine
    # and its load (0.17 s for 20,000 variants on a quiet 2-core machine).
    for n in (20_000, 80_000, 320_000):
        params = np.column_stack([np.linspace(250, 310, n), np.linspace(0.1, 0.3, n)])

        def work():
            dicycle.ensemble(["input.force", "initial.theta"], params, ["end.x"],
                             input={"beta": 0.01}, stop={"rule": "handlebar"})

        ticks, took = ticks_during(work)
        if took > 0.2:
            break
    assert took > 0.2, "too short to tell"
    assert ticks >= 20, (ticks, took)
