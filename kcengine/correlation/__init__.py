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

Comparison (its second part)::

    from kcengine.correlation import compare

    c = compare(m.result, result, test)                   # aligned by the excitation, metrics with bands
    print(c.metrics_table())                              # measured, simulated, delta, delta %, band, flag

- :mod:`~kcengine.correlation.align`: the excitation, the shift, rates and loop counts (:func:`align`);
- :mod:`~kcengine.correlation.loops`: hysteresis widths at set-up;
- :mod:`~kcengine.correlation.tolerance`: tolerance bands per metric (defaults, CSV, a Tolerances sheet);
- :mod:`~kcengine.correlation.compare`: :func:`compare` and :class:`Comparison`.

The formats and examples: docs/correlation.md (import), docs/correlation-compare.md (comparison).
"""

from .align import Alignment, align, estimate_shift, excitation_channel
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
from .compare import ChannelComparison, Comparison, MetricComparison, compare
from .loops import hysteresis_width
from .measurement import Measurement, MeasurementFileError, read_measurement
from .tolerance import Band, Bands, ToleranceError, default_bands, read_bands
from .units import Unit, UnitError, conversion, parse_unit

__all__ = [
    "MAP_SHEET",
    "Alignment",
    "Band",
    "Bands",
    "ChannelComparison",
    "Comparison",
    "MetricComparison",
    "ToleranceError",
    "align",
    "compare",
    "default_bands",
    "estimate_shift",
    "excitation_channel",
    "hysteresis_width",
    "read_bands",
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
