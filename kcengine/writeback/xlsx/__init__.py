"""The headless workbook adapter: the .xlsx package written part by part (see :mod:`.plan`)."""
