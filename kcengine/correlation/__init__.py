"""Correlation with the physical rig: measurements read into kcrig channels, compared with runs.

Import (this package's first part)::

    from kcengine.correlation import read_measurement

    m = read_measurement("roll_test.mat")                 # SPMM-style names: workbooks/channel_map_spmm.csv
    m = read_measurement("roll_test.csv", "my_map.csv")   # or a map of your own (or a workbook's sheet)
    m.result.get_channel("FL toe")                        # deg, on the file's own time base
    print(m.summary())                                    # the channels unmapped and missing, the sampling

- :mod:`~kcengine.correlation.units`: unit strings -> SI factors (:func:`parse_unit`, :func:`conversion`);
- :mod:`~kcengine.correlation.channel_map`: the channel map (names, units, signs, offsets), its files;
- :mod:`~kcengine.correlation.readers`: CSV, MATLAB and MDF4 files as the rig wrote them;
- :mod:`~kcengine.correlation.measurement`: :func:`read_measurement` and :class:`Measurement`.

The format and an example: docs/correlation.md.
"""

from .channel_map import (
    MAP_SHEET,
    ChannelMap,
    ChannelMapError,
    MapEntry,
    load_channel_map,
    read_channel_map_csv,
    read_channel_map_sheet,
    spmm_channel_map,
    spmm_map_path,
    workbook_channel_map,
)
from .measurement import Measurement, MeasurementFileError, read_measurement
from .units import Unit, UnitError, conversion, parse_unit

__all__ = [
    "MAP_SHEET",
    "ChannelMap",
    "ChannelMapError",
    "MapEntry",
    "Measurement",
    "MeasurementFileError",
    "Unit",
    "UnitError",
    "conversion",
    "load_channel_map",
    "parse_unit",
    "read_channel_map_csv",
    "read_channel_map_sheet",
    "read_measurement",
    "spmm_channel_map",
    "spmm_map_path",
    "workbook_channel_map",
]
