"""Analysis of simulated runs: roll-over shape (Hansen transform, Pratt circle fit, ``rollover``),
energy return (``energy``), the GRF's high-pass residual (``grf``) and the figures (``plots``).

Rule: imports only :mod:`footenv.common`; works on plain arrays and results, never on a model.
"""
