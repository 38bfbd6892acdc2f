"""Whether the FMU can assemble a vehicle: geometry is checked only by the FMU, in one implementation.

``check_assembly(load_vehicle(path))`` instantiates the FMU with the vehicle and initialises it; an
FMU error (its logged message) becomes a :class:`~kcengine.errors.VehicleFileError` naming the schema
key the message names, if any.
"""

from __future__ import annotations

import os

from ..errors import FmuError, VehicleFileError
from ..plan.schedule import Schedule
from ..vehicle import Vehicle, load_vehicle, vehicle_schema
from .rig import VirtualKCTestRig

__all__ = ["check_assembly"]


def check_assembly(
    vehicle: Vehicle | str | os.PathLike[str], fmu_path: str | os.PathLike[str] | None = None
) -> Vehicle:
    """Run the FMU (``fmu_path`` or the default one) for one sample with ``vehicle`` (a loaded
    :class:`Vehicle` or a file, loaded first); return the vehicle, or raise VehicleFileError."""
    if not isinstance(vehicle, Vehicle):
        vehicle = load_vehicle(vehicle)
    try:
        with VirtualKCTestRig(fmu_path, vehicle=vehicle) as rig:
            rig.run(Schedule(stop_time=0.01, sample_rate=100.0, name="assembly check", variables=rig.catalog))
    except FmuError as exc:
        text = " ".join(exc.messages) or exc.detail or str(exc)
        keys = [k for k in vehicle_schema() if k in text]
        key = max(keys, key=len) if keys else None
        raise VehicleFileError(
            str(vehicle.path), key, "a vehicle the FMU can assemble", f"{exc.function} failed: {text}"
        ) from exc
    return vehicle
