"""The sampling of a measurement file without a time channel, as a user gives it: the command-line
options of ``kcrig compare`` and ``kcrig report`` and the keywords of
:func:`~kcengine.correlation.measurement.read_measurement` they become (no numpy here: the CLI's
parser imports it)."""

from __future__ import annotations

from typing import Any

__all__ = ["add_sampling_options", "sampling_of"]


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
