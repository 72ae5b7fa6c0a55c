"""The benchmarks' summary statistics: medians and 90th percentiles that skip missing values."""

from __future__ import annotations

import math
import statistics


def median(values) -> float | None:
    """The median of the values that are not None (None when there are none)."""
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def p90(values) -> float | None:
    """The 90th percentile of the values that are not None, as the value ranked at
    ⌈0.9 n⌉ (no interpolation; None when there are none)."""
    values = sorted(v for v in values if v is not None)
    return values[min(len(values) - 1, math.ceil(0.9 * len(values)) - 1)] if values else None
