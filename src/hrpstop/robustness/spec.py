r"""Disturbance distributions: what a Monte Carlo draws each trial from.

A spec is the ``key=value`` syntax of :func:`hrpstop.sim.disturbances.parse_disturbance`
where a value may also be a uniform range::

    push=U(0,30),push_dir=U(-3.14,3.14),push_time=U(0,0.3),mass_error=U(-0.1,0.1),
    friction=U(0.4,1.0),ft_noise=5

* ``NUMBER``: the same value in every trial;
* ``U(LO,HI)``: uniform on [LO, HI) (``LO <= HI``; ``U(a,a)`` is the constant a).

Keys are the fields of :class:`~hrpstop.sim.disturbances.Disturbance` except
``seed``: each trial's noise seed is derived from the Monte Carlo seed and the
trial index, never given. Both ends of a range must be valid values of the key
(the same bounds as a single disturbance), each key may appear once, and the
keys are drawn in the order of the :class:`Disturbance` fields whatever the
order of the text, so a spec and its canonical form (:meth:`DisturbanceSpec.text`)
draw the same trials.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from hrpstop.errors import ConfigError, HrpstopError
from hrpstop.sim.disturbances import Disturbance

__all__ = ["DISTURBANCE_KEYS", "Constant", "DisturbanceSpec", "Uniform", "parse_spec"]

#: Keys a spec may set (every :class:`Disturbance` field but the derived ``seed``).
DISTURBANCE_KEYS: tuple[str, ...] = tuple(
    f.name for f in dataclasses.fields(Disturbance) if f.name != "seed"
)
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_UNIFORM = re.compile(rf"^U\(\s*({_NUMBER})\s*,\s*({_NUMBER})\s*\)$")
_CONSTANT = re.compile(rf"^{_NUMBER}$")


@dataclass(frozen=True)
class Constant:
    """The same value in every trial (in the key's unit)."""

    value: float

    def draw(self, rng: np.random.Generator) -> float:
        """The value (draws nothing from ``rng``)."""
        return self.value

    @property
    def low(self) -> float:
        """Smallest value."""
        return self.value

    @property
    def high(self) -> float:
        """Largest value."""
        return self.value

    def text(self) -> str:
        """The spec syntax."""
        return repr(self.value)


@dataclass(frozen=True)
class Uniform:
    """Uniform on [low, high) (in the key's unit)."""

    low: float
    high: float

    def draw(self, rng: np.random.Generator) -> float:
        """One draw (one call of ``rng.uniform``)."""
        return float(rng.uniform(self.low, self.high))

    def text(self) -> str:
        """The spec syntax."""
        return f"U({self.low!r},{self.high!r})"


Distribution = Constant | Uniform


@dataclass(frozen=True)
class DisturbanceSpec:
    """A distribution per disturbance key (keys left out keep their nominal value).

    Attributes:
        items: ``(key, distribution)`` pairs in :data:`DISTURBANCE_KEYS` order.
    """

    items: tuple[tuple[str, Distribution], ...] = ()

    def __post_init__(self) -> None:
        keys = [k for k, _ in self.items]
        if len(set(keys)) != len(keys):
            raise ConfigError(f"disturbance spec repeats a key: {keys}")
        for key, dist in self.items:
            if key not in DISTURBANCE_KEYS:
                raise ConfigError(
                    f"unknown disturbance key {key!r}; valid keys: {', '.join(DISTURBANCE_KEYS)}"
                )
            if not (math.isfinite(dist.low) and math.isfinite(dist.high)):
                raise ConfigError(f"disturbance {key}={dist.text()}: bounds must be finite")
            if dist.low > dist.high:
                raise ConfigError(
                    f"disturbance {key}={dist.text()}: the low end exceeds the high end"
                )
            for end in {dist.low, dist.high}:
                try:
                    Disturbance(**{key: end})
                except HrpstopError as error:
                    raise ConfigError(f"disturbance {key}={dist.text()}: {error}") from None
        order = {k: i for i, k in enumerate(DISTURBANCE_KEYS)}
        if keys != sorted(keys, key=order.__getitem__):
            object.__setattr__(
                self, "items", tuple(sorted(self.items, key=lambda kv: order[kv[0]]))
            )

    def get(self, key: str) -> Distribution | None:
        """The distribution of ``key``, or None when the spec leaves it nominal."""
        return dict(self.items).get(key)

    @property
    def is_random(self) -> bool:
        """Whether any key is a proper range."""
        return any(isinstance(d, Uniform) and d.low < d.high for _, d in self.items)

    def draw(self, rng: np.random.Generator, seed: int) -> Disturbance:
        """One trial's disturbance; ``seed`` seeds its sensor noise."""
        values: dict[str, Any] = {key: dist.draw(rng) for key, dist in self.items}
        return Disturbance(**values, seed=seed)

    def text(self) -> str:
        """The canonical spec (parses back to an equal spec)."""
        return ",".join(f"{k}={d.text()}" for k, d in self.items)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{key: number}`` or ``{key: {"uniform": [low, high]}}``."""
        return {
            k: d.value if isinstance(d, Constant) else {"uniform": [d.low, d.high]}
            for k, d in self.items
        }


def _split(text: str) -> list[str]:
    """Split on the commas outside parentheses."""
    items, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch == "(":
            depth += 1
            if depth > 1:
                raise ConfigError(f"nested parentheses in disturbance spec {text!r}")
        elif ch == ")":
            depth -= 1
            if depth < 0:
                raise ConfigError(f"unbalanced ')' in disturbance spec {text!r}")
        elif ch == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    if depth:
        raise ConfigError(f"unbalanced '(' in disturbance spec {text!r}")
    items.append(text[start:])
    return items


def parse_spec(text: str) -> DisturbanceSpec:
    """Parse a disturbance distribution spec (the module docstring has the syntax).

    Raises:
        ConfigError: On an empty item, a missing ``=``, an unknown or repeated key,
            ``seed`` (derived per trial), a value that is neither a number nor
            ``U(LO,HI)``, a reversed range, or a value out of the key's valid range.
            The message says which item and what would be valid.
    """
    text = text.strip()
    if not text:
        return DisturbanceSpec()
    items: list[tuple[str, Distribution]] = []
    for raw in _split(text):
        key, sep, value = raw.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise ConfigError(
                f"malformed disturbance item {raw.strip()!r}: expected KEY=NUMBER or "
                f"KEY=U(LO,HI); keys: {', '.join(DISTURBANCE_KEYS)}"
            )
        if key == "seed":
            raise ConfigError(
                "a Monte Carlo disturbance spec takes no 'seed': each trial's seed is derived "
                "from --seed and the trial index"
            )
        if key not in DISTURBANCE_KEYS:
            raise ConfigError(
                f"unknown disturbance key {key!r}; valid keys: {', '.join(DISTURBANCE_KEYS)}"
            )
        if m := _UNIFORM.match(value):
            dist: Distribution = Uniform(float(m.group(1)), float(m.group(2)))
        elif _CONSTANT.match(value):
            dist = Constant(float(value))
        else:
            raise ConfigError(
                f"disturbance {key}={value!r}: expected a number or U(LO,HI), e.g. {key}=U(0,1)"
            )
        items.append((key, dist))
    return DisturbanceSpec(tuple(items))
