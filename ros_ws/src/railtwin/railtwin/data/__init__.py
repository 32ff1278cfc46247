"""Data files of the core: the sensor layout."""
