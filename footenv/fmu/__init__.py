"""FMI 2.0 co-simulation face of footenv: the ``FootProsthesis`` FMU.

* :mod:`footenv.fmu.interface` -- its variables (one table, units) and modelDescription.xml;
* :mod:`footenv.fmu.slave` -- its behaviour over :class:`footenv.model.FootModel`
  (FMI states, status codes, FMU state save/restore);
* :mod:`footenv.fmu.worker` -- the Python worker process that serves the native library;
* ``native/`` -- the native FMI library (C) and the FMI 2.0 declarations it uses;
* :mod:`footenv.fmu.build` -- ``build_fmu(out)``, also ``footenv fmu build --out PATH``.

No Python runs inside the master: the native library starts the worker with
a Python interpreter that has numpy, scipy and pymunk.
"""
