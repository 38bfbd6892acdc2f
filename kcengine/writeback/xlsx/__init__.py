"""The headless workbook adapter: the .xlsx package written part by part (see :mod:`..plan`).

:class:`XlsxBook` reads a workbook file's sheets and writes a run's results into it: new and
replaced sheets are generated (:mod:`.sheet_xml`, rows in C by :mod:`.native_rows`), the few parts
that change edited with lxml (:mod:`.workbook_xml`, :mod:`.styles`, :mod:`.edit` for the Tests
sheet), charts and pictures taken from :mod:`.drawing`, and every other part copied byte for byte
(:mod:`.zipcopy`); the file is replaced atomically (:mod:`.book`).

Choices, measured in benchmarks/bench_workbook.py: text goes in as inline strings (the shared
strings the user's sheets index into stay untouched); a cell carries its reference only where it
does not follow the cell before it (Excel, LibreOffice and openpyxl infer the rest; every reference
would make the sheet XML a third larger); new parts are deflated at level 1 by ISA-L when installed
(3x zlib's speed, as small), in segments side by side in threads.
"""

from .book import XlsxBook, lock_reason, owner_file

__all__ = ["XlsxBook", "lock_reason", "owner_file"]
