"""FMI 2.0 co-simulation face of footenv: the ``FootProsthesis`` FMU.

* :mod:`fmu.foot_slave` -- the PythonFMU slave class, a thin face on
  :class:`footenv.model.FootModel` (variables, units and semantics in its doc).
* :mod:`fmu.build` -- ``build_fmu(out)`` packs it into ``FootProsthesis.fmu``;
  also ``footenv fmu build --out PATH`` and ``python -m fmu.build --out PATH``.

The FMU runs in the Python interpreter of the program that loads it, which
needs ``footenv`` installed. Building needs ``pythonfmu``
(``pip install "footenv[fmu]"``).
"""
