"""Excel through xlwings: the workbook adapter of the add-in and the entry points its ribbon calls."""
