"""What every defence shares: declared, checked parameters (as ART's classes do)."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..config import ConfigError


@dataclass
class Defence:
    """Subclasses are dataclasses; `check()` validates each declared parameter."""

    def __post_init__(self) -> None:
        self.check()

    def check(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            lo_hi = f.metadata.get("range") if f.metadata else None
            if lo_hi is not None and not (lo_hi[0] <= v <= lo_hi[1]):
                raise ConfigError(f"{type(self).__name__}.{f.name} must be in [{lo_hi[0]}, {lo_hi[1]}], got {v!r}")
            choices = f.metadata.get("choices") if f.metadata else None
            if choices is not None and v not in choices:
                raise ConfigError(f"{type(self).__name__}.{f.name} must be one of {choices}, got {v!r}")

    def params(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def clean_threshold(clean_scores: np.ndarray, fpr: float) -> float:
    """The score above which at most `fpr` of clean scores lie: a threshold set on clean data only."""
    s = np.sort(np.asarray(clean_scores, dtype=np.float64))
    if s.size == 0:
        raise ConfigError("no clean reference scores to set a threshold from")
    k = int(np.ceil((1 - fpr) * s.size)) - 1
    return float(s[min(max(k, 0), s.size - 1)])
