"""The headless workbook adapter: the .xlsx package written part by part (see :mod:`..plan`).

:class:`XlsxBook` reads a workbook file's sheets and writes a run's results into it: new and
replaced sheets are generated, the few changed parts (workbook, styles, the Tests sheet) edited,
and every other part copied byte for byte; the file is replaced atomically.
"""

from .book import XlsxBook, lock_reason, owner_file

__all__ = ["XlsxBook", "lock_reason", "owner_file"]
