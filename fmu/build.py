"""Build FootProsthesis.fmu, the FMI 2.0 co-simulation FMU of fmu.foot_slave, with PythonFMU.

    python -m fmu.build --out PATH        (same as: footenv fmu build --out PATH)

PythonFMU copies a script (:data:`ENTRY_SCRIPT`, and its own Python sources)
into the FMU's ``resources`` and adds its native FMI library. footenv is not
copied: the script imports the slave class, and with it footenv, from the
Python interpreter that loads the FMU. Keeping the packed script to one import
also keeps PythonFMU from re-creating (and keeping) the slave classes at every
instantiation, which it does for classes defined in the packed script.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

MODEL_NAME = "FootProsthesis"
ENTRY_MODULE = "footprosthesis_fmu"
ENTRY_SCRIPT = '''"""Packed into FootProsthesis.fmu by fmu.build: the slave class comes from the footenv
installation of the Python interpreter that loads the FMU."""
import ctypes
import sys

if locals() is not globals():
    # PythonFMU (0.6.5 to 0.7.0, findClass) runs this script again, with separate locals,
    # at every instantiation and then releases the module's namespace, which it only
    # borrowed; one reference per run keeps the namespace alive for the next instance.
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))

try:
    from fmu.foot_slave import FootProsthesis
except ImportError as exc:
    message = ("FootProsthesis.fmu runs the footenv simulator in the Python interpreter that loads "
               f"the FMU, and that interpreter ({sys.executable}, Python {sys.version.split()[0]}) "
               f"cannot import it ({exc}). Install footenv into it: pip install footenv "
               "(or pip install -e <footenv checkout>).")
    sys.stderr.write(message + "\\n")
    raise ImportError(message) from exc
'''


def fmu_destination(out: str | Path) -> Path:
    """The .fmu file to write for ``out``: a file name ending in .fmu, or an existing
    folder (then ``FootProsthesis.fmu`` in it)."""
    out = Path(out)
    if out.is_dir():
        return out / f"{MODEL_NAME}.fmu"
    if out.suffix != ".fmu":
        raise ValueError(f"--out {out}: expected a file name ending in .fmu or an existing folder")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"--out {out}: folder {folder} does not exist")
    return out


def build_fmu(out: str | Path = f"{MODEL_NAME}.fmu") -> Path:
    """Write ``FootProsthesis.fmu`` to ``out`` (see :func:`fmu_destination`); return its path.

    The file appears whole or not at all. Raises ValueError for a bad ``out``,
    ImportError when pythonfmu is not installed.
    """
    dest = fmu_destination(out)
    try:
        from pythonfmu import FmuBuilder
    except ImportError as exc:
        raise ImportError(f"building the FMU needs pythonfmu ({exc}); install it with "
                          "pip install \"footenv[fmu]\"") from exc
    tmp = dest.with_name(f".{dest.stem}.{os.getpid()}.tmp.fmu")
    # the builder imports the script as a top-level module and leaves its folder
    # on sys.path; undo both so that loading the FMU later imports the packed copy
    saved_path = list(sys.path)
    saved_module = sys.modules.get(ENTRY_MODULE)
    try:
        with tempfile.TemporaryDirectory(prefix="footenv_fmu_") as folder:
            script = Path(folder) / f"{ENTRY_MODULE}.py"
            script.write_text(ENTRY_SCRIPT, encoding="utf-8")
            FmuBuilder.build_FMU(script, dest=tmp)
        os.replace(tmp, dest)
    finally:
        sys.path[:] = saved_path
        if saved_module is None:
            sys.modules.pop(ENTRY_MODULE, None)
        else:
            sys.modules[ENTRY_MODULE] = saved_module
        if tmp.exists():
            tmp.unlink()
    return dest


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fmu.build", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=f"{MODEL_NAME}.fmu",
                        help=f"FMU file (.fmu) or existing folder (default: ./{MODEL_NAME}.fmu)")
    args = parser.parse_args(argv)
    try:
        path = build_fmu(args.out)
    except (ValueError, ImportError) as exc:
        print(f"python -m fmu.build: error: {exc}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
