"""Wall-clock latency of each pipeline stage, for the episode report (not simulation state)."""

from __future__ import annotations

import time
from collections import defaultdict
from contextlib import contextmanager

import numpy as np


class LatencyLog:
    """Collects per-call wall times (ms) by stage name; systems share one per episode."""

    def __init__(self):
        self._samples: dict[str, list[float]] = defaultdict(list)

    @contextmanager
    def time(self, stage: str):
        start = time.perf_counter()
        try:
            yield
        finally:
            self._samples[stage].append((time.perf_counter() - start) * 1e3)

    def record(self, stage: str, ms: float) -> None:
        self._samples[stage].append(ms)

    def summary(self) -> dict[str, dict[str, float]]:
        """Mean, p95, max and count of each stage."""
        out = {}
        for stage, values in self._samples.items():
            a = np.asarray(values)
            out[stage] = {
                "mean": round(float(a.mean()), 3),
                "p95": round(float(np.percentile(a, 95)), 3),
                "max": round(float(a.max()), 3),
                "count": len(a),
            }
        return out

    def mean(self, stage: str) -> float | None:
        values = self._samples.get(stage)
        return round(float(np.mean(values)), 3) if values else None
