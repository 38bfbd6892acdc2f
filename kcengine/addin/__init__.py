"""Building and installing the Excel add-in (``kcrig addin build``/``install``) from the text sources in addin/."""
