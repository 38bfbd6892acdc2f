"""Stage 5, analysis: metrics and the compliance matrix, from results alone."""
