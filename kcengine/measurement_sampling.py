"""The sampling of a measurement file without a time channel, as a user gives it: the command-line
options of ``kcrig compare`` and ``kcrig report`` and the keywords of
:func:`~kcengine.correlation.measurement.read_measurement` they become (no numpy here: the CLI's
parser imports it)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

__all__ = ["Sampling", "add_sampling_options", "parse_sampling", "sampling_of"]


def add_sampling_options(parser: Any) -> None:
    """``--sample-rate`` / ``--samples-per-loop``: the sampling of a measurement without a time channel."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--sample-rate", type=float, default=None, metavar="HZ",
                       help="for a measurement without a time channel: its sample rate")
    group.add_argument("--samples-per-loop", type=int, default=None, metavar="N",
                       help="for a measurement without a time channel sampled per loop (SPMM: 1024): its samples "
                            "per excitation loop (a loop lasts the test's cycle time)")


def sampling_of(options: Any, test: Any) -> dict[str, Any]:
    """The sampling keywords of :func:`read_measurement` from ``options`` (``sample_rate``,
    ``samples_per_loop``: command-line options or a Settings cell) for a measurement of ``test``: a
    loop lasts the test's cycle time. Empty when neither is given (the file's own time channel)."""
    rate = getattr(options, "sample_rate", None)
    per_loop = getattr(options, "samples_per_loop", None)
    if rate is not None:
        return {"sample_rate": float(rate)}
    if per_loop is not None:
        return {"samples_per_loop": int(per_loop), "loop_time": float(test.cycle_time)}
    return {}


@dataclass(frozen=True)
class Sampling:
    """A measurement's sampling as a workbook's Settings cell gives it (the fields of the options)."""

    sample_rate: float | None = None
    samples_per_loop: int | None = None


def parse_sampling(text: object) -> Sampling:
    """``"100 Hz"`` or ``"1024 per loop"`` (a Settings cell) as a :class:`Sampling`; ValueError saying
    what is expected otherwise."""
    words = " ".join(str(text).split()).lower()
    found = re.fullmatch(r"([0-9]*\.?[0-9]+(?:e[+-]?[0-9]+)?)\s*(hz|per loop)", words)
    if found is None:
        raise ValueError("a sample rate ('100 Hz') or samples per loop ('1024 per loop')")
    number = float(found.group(1))
    if found.group(2) == "hz":
        if not number > 0:
            raise ValueError("a sample rate above 0 Hz")
        return Sampling(sample_rate=number)
    if number < 2 or number != int(number):
        raise ValueError("a whole number of samples per loop, at least 2")
    return Sampling(samples_per_loop=int(number))
