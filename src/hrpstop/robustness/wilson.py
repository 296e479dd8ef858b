r"""Wilson score intervals for success rates.

For k successes in n trials, p̂ = k / n and z the two-sided normal quantile
(1.96 for 95 %), the Wilson interval is

.. math::

    \frac{\hat p + z^2 / 2n}{1 + z^2 / n}
    \pm \frac{z}{1 + z^2 / n} \sqrt{\frac{\hat p (1 - \hat p)}{n} + \frac{z^2}{4 n^2}}

It stays inside [0, 1] and keeps a sensible width at k = 0 or k = n, where the
normal (Wald) interval collapses to a point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hrpstop.errors import ConfigError

__all__ = ["Z95", "Rate", "wilson_interval"]

Z95 = 1.959963984540054  # [1] two-sided 95 % normal quantile


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """(low, high) Wilson score interval of k successes in n trials; (0, 1) for n = 0.

    Raises:
        ConfigError: Unless 0 <= k <= n and z > 0.
    """
    if not (0 <= k <= n) or z <= 0:
        raise ConfigError(f"wilson_interval needs 0 <= k <= n and z > 0; got {k=}, {n=}, {z=}")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n))
    low, high = max(0.0, centre - half), min(1.0, centre + half)
    if k == 0:
        low = 0.0
    if k == n:
        high = 1.0
    return low, high


@dataclass(frozen=True)
class Rate:
    """A success rate with its 95 % Wilson interval.

    Attributes:
        successes: k.
        trials: n.
    """

    successes: int
    trials: int

    @property
    def rate(self) -> float | None:
        """K / n, or None for n = 0."""
        return self.successes / self.trials if self.trials else None

    @property
    def interval(self) -> tuple[float, float]:
        """The 95 % Wilson interval."""
        return wilson_interval(self.successes, self.trials)

    def to_dict(self) -> dict[str, float | int | None]:
        """JSON-ready: k, n, rate, low, high."""
        low, high = self.interval
        return {
            "successes": self.successes,
            "trials": self.trials,
            "rate": self.rate,
            "low": low,
            "high": high,
        }

    def text(self) -> str:
        """``"k/n 0.93 [0.85, 0.97]"``."""
        if not self.trials:
            return "0/0 -"
        low, high = self.interval
        return f"{self.successes}/{self.trials} {self.rate:.2f} [{low:.2f}, {high:.2f}]"
