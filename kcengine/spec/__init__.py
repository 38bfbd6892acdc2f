"""Stage 1, test specifications: the workbook layout and the validated tests it holds."""
