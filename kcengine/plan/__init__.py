"""Stage 2, plans: schedules and segments, the standard schedules and sequences of tests."""
