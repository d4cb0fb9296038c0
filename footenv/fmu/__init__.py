"""FMI co-simulation face of footenv: the ``FootProsthesis`` FMU, FMI 2.0 or 3.0.

Rule: a face. The variables map onto the model's calls; no physics, sensors or units of its own.

* :mod:`footenv.fmu.interface` -- its variables (one table, units) and its modelDescription.xml
  (one writer for both FMI versions);
* :mod:`footenv.fmu.slave` -- its behaviour over :class:`footenv.model.FootModel`
  (FMI states, status codes, FMU state save/restore);
* :mod:`footenv.fmu.wire` -- the protocol between the native library and the worker
  (one table, from which ``native/wire.h`` is generated);
* :mod:`footenv.fmu.worker` -- the Python worker process that serves the native library;
* ``native/`` -- the native FMI libraries (C: ``footprosthesis.c`` for FMI 2.0,
  ``footprosthesis3.c`` for FMI 3.0, ``link.h`` shared, ``wire.h`` generated) and the FMI declarations they use;
* :mod:`footenv.fmu.build` -- ``build_fmu(out, fmi_version=2)``, also
  ``footenv fmu build --out PATH [--fmi-version 3]``;
* :mod:`footenv.fmu.timing` -- ``footenv fmu bench``, the FMU's wall times.

No Python runs inside the master: the native library starts the worker with
a Python interpreter that has numpy, scipy and pymunk.
"""
