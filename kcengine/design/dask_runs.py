"""A design's test runs on a Dask cluster: a ``LocalCluster`` on this machine, or a scheduler's address.

Each Dask worker process opens the FMU once (a rig kept per FMU path in the worker, as the ``--jobs``
pool's workers do) and runs the tests it is given, each with its variant's car; the rig keeps the
state after a set-up for the next test with the same car and set-up (its cache knows the car by the
vehicle data's digest). A variant travels as its vehicle data, not as a path: a worker on another
machine writes it into a folder of its own, named by the content. What comes back is the test's
metrics, or its error's message: a failed variant is reported and the others go on.

The FMU must be at the same path on every worker (on a cluster: a shared folder); a worker that
cannot open it fails its tests with that message.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .. import interrupts
from ..errors import KcrigError
from ..spec.kctest import KCTest
from ..vehicle import Vehicle, load_vehicle

__all__ = ["DaskUnavailableError", "run_on_dask"]

_RIGS: dict[str | None, Any] = {}  # in a Dask worker process: its rig per FMU path
_CARS: dict[str, Vehicle] = {}  # ... and the cars it has written, by content digest


class DaskUnavailableError(KcrigError):
    """Dask (``dask[distributed]``) is not installed, or the scheduler cannot be reached."""


def _car_here(name: str, text: str) -> Vehicle:
    """The variant whose vehicle file text is ``text``, as a file of this worker's own folder."""
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    car = _CARS.get(digest)
    if car is None:
        folder = Path(tempfile.gettempdir()) / f"kcrig-dask-variants-{os.getpid()}"
        folder.mkdir(exist_ok=True)
        path = folder / f"{name}-{digest}.json"
        if not path.exists():
            tmp = path.with_name(f".{path.name}.tmp")
            tmp.write_text(text, encoding="utf-8")
            os.replace(tmp, path)
        car = _CARS[digest] = load_vehicle(path)
    return car


def _run_task(fmu_path: str | None, test: KCTest, car_name: str, car_text: str) -> tuple[bool, Any]:
    """In a Dask worker: run ``test`` on the variant; (True, its metric rows) or (False, the message)."""
    from ..run.rig import VirtualKCTestRig, run_test
    from .doe import _metric_rows

    try:
        rig = _RIGS.get(fmu_path)
        if rig is None:
            rig = _RIGS[fmu_path] = VirtualKCTestRig(fmu_path)
        rig.vehicle = _car_here(car_name, car_text)
        return True, _metric_rows(run_test(rig, test))
    except (KcrigError, OSError) as exc:
        return False, str(exc)


def _close_rigs() -> None:
    """In a Dask worker: close its rigs (each removes its extracted FMU) and forget its cars."""
    while _RIGS:
        _, rig = _RIGS.popitem()
        rig.close()
    _CARS.clear()


def _client(scheduler: str | None, workers: int) -> tuple[Any, Any]:
    """A client of the scheduler at ``scheduler``, or of a new ``LocalCluster`` of ``workers`` single-
    threaded worker processes (None: the usable CPUs); (client, the cluster to close or None)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise DaskUnavailableError("Dask runs need dask[distributed] (pip install 'dask[distributed]'); "
                                   "or run with the --jobs process pool") from None
    if scheduler is not None:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError) as exc:
            raise DaskUnavailableError(f"the Dask scheduler at {scheduler!r} cannot be reached ({exc})") from None
    from ..run.processes import default_jobs

    cluster = LocalCluster(n_workers=workers or default_jobs(), threads_per_worker=1, processes=True,
                           dashboard_address=None)
    return Client(cluster), cluster


def run_on_dask(
    tasks: Sequence[tuple[KCTest, Vehicle]],
    fmu_path: str | os.PathLike[str] | None,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> list[tuple[bool, Any]]:
    """Run each (test, car) of ``tasks`` on Dask; per task, in order, (True, metric rows) or (False,
    message). ``scheduler``: an address (``tcp://host:8786``), else a LocalCluster of ``workers``."""
    client, cluster = _client(scheduler, workers or 0)
    try:
        from distributed import as_completed

        fmu = None if fmu_path is None else str(Path(fmu_path).resolve())
        futures = {}
        for k, (test, car) in enumerate(tasks):
            text = json.dumps(dict(car.raw), indent=1)
            future = client.submit(_run_task, fmu, test, Path(car.path).stem, text, pure=False)
            futures[future] = k
        results: list[tuple[bool, Any]] = [(False, "not run")] * len(tasks)
        for done, future in enumerate(as_completed(futures), 1):
            interrupts.check()  # a Ctrl-C Python lost: the cluster's work is cancelled on the way out
            try:
                results[futures[future]] = future.result()
            except Exception as exc:  # noqa: BLE001 -- a worker that died: this task fails, the others go on
                results[futures[future]] = (False, f"the Dask worker failed: {exc}")
            if progress is not None:
                progress(done, len(tasks))
        return results
    finally:
        with contextlib.suppress(Exception):  # a cluster already gone: nothing of ours is left on it
            client.run(_close_rigs)  # the workers' extracted FMUs removed, on a cluster that lives on too
        client.close()
        if cluster is not None:
            cluster.close()
