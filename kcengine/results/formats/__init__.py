"""One module per result file format: writers take a result, readers build one."""
