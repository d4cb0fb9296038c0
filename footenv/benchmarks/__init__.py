"""Benchmarks: wall times and accuracy of the presets (``footenv bench``), and the OpenSim peer.

Rule: measures the library and its faces; only the layers above it import it (the
sweep's own benchmark, :mod:`footenv.sweep.bench`, and the command line).
"""
