"""The ``railtwin`` command line."""
