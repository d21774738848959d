"""The ``pingrasp`` command line (entry point :func:`pingrasp.cli.main.main`)."""
