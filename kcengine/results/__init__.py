"""The result of a run (its channels, schedule and vehicle snapshot) and its files."""
