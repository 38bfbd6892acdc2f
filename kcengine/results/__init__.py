"""The result of a run (its channels, metadata, recorded inputs, schedule and vehicle snapshot,
:mod:`.result`) and its files (:mod:`.files`: ``save`` / ``load``, one module per format in
:mod:`.formats`). Importing the result does not import the formats (asammdf, scipy.io)."""

from .result import KCResult

__all__ = ["KCResult"]
