"""Concurrent calls from threads give the same results as serial ones (the GIL is released
during the fits, so they do run concurrently)."""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import List, Tuple

import incal

from conftest import normalise


def job(seed: int) -> Tuple[str, str]:
    data = incal.simulate(seed=seed, positions=60)
    az = incal.simulate(seed=seed, set="azimuth", positions=60)
    a = incal.calibrate(data, objective="tilt")
    b = incal.calibrate(data, objective="joint", azimuth_data=az)
    return normalise(a.to_json()), normalise(b.to_json())


def test_threads_match_serial() -> None:
    seeds = list(range(12))
    serial: List[Tuple[str, str]] = [job(s) for s in seeds]
    with ThreadPoolExecutor(max_workers=4) as ex:
        threaded = list(ex.map(job, seeds))
    assert threaded == serial


def test_field_and_runs_in_threads() -> None:
    shots = [incal.simulate_shots(seed=s) for s in range(4)]
    serial = [incal.field.loo(s, axis="z").accuracy_deg for s in shots]
    with ThreadPoolExecutor(max_workers=2) as ex:
        threaded = list(ex.map(lambda s: incal.field.loo(s, axis="z").accuracy_deg, shots))
    assert threaded == serial
