"""Build FootProsthesis.fmu (FMI 2.0 or 3.0): the native library, compiled here, over the footenv model.

    footenv fmu build --out PATH [--fmi-version 3]   (or: python -m footenv.fmu.build ...)

The FMU holds

* ``modelDescription.xml``, from :mod:`footenv.fmu.interface`;
* ``binaries/linux64/FootProsthesis.so`` (FMI 3.0: ``binaries/x86_64-linux/``),
  compiled from ``native/footprosthesis.c`` (FMI 3.0: ``native/footprosthesis3.c``)
  with the system C compiler (``$CC``, else ``gcc``, else ``cc``), with this
  build's GUID (FMI 3.0: instantiation token) and the path of the Python
  interpreter that runs the build (:data:`sys.executable`) compiled in; the
  build first checks that ``native/wire.h`` is the header generated from
  :mod:`footenv.fmu.wire`;
* ``resources/footenv/``, a copy of the footenv package that builds it, and
  ``resources/footprosthesis_worker.py``, the worker's entry script.

The library runs the worker with that interpreter, or with
``$FOOTENV_FMU_PYTHON`` when set; it needs numpy, scipy and pymunk, not footenv.
Only Linux on x86-64 is built (the library uses POSIX process and socket calls).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import footenv

from .interface import MODEL_NAME, model_description
from .slave import Status
from .wire import check_header
from .worker import REQUIREMENTS

NATIVE = Path(__file__).resolve().parent / "native"
WORKER_SCRIPT = "footprosthesis_worker.py"
PYTHON_ENV = "FOOTENV_FMU_PYTHON"
ENTRY_SCRIPT = '''"""Entry script of the FootProsthesis FMU's Python worker, started by the FMU's library as
    <python> -E footprosthesis_worker.py <socket fd> <instance name> <fmi2|fmi3>
It checks what the interpreter needs, then serves the library with the footenv packed beside it."""
import os
import socket
import struct
import sys

REQUIREMENTS = {requirements}


def fail(message):
    """Tell the library why the worker cannot start (a fatal first reply), and stop."""
    text = message.encode("utf-8")
    payload = struct.pack("=BI", {fatal}, 1) + struct.pack("=BI", {fatal}, len(text)) + text
    sock = socket.socket(fileno=int(sys.argv[1]))
    sock.sendall(struct.pack("=I", len(payload)) + payload)
    sys.exit(3)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    version = sys.version.split()[0]
    if sys.version_info < (3, 10):
        fail("the Python interpreter {{}} that runs the FootProsthesis FMU is Python {{}}; it needs 3.10 or "
             "newer: point {env} at one".format(sys.executable, version))
    import importlib.util
    missing = [name for name in REQUIREMENTS if importlib.util.find_spec(name) is None]
    if missing:
        install = " ".join('"{{}}"'.format(spec) for spec in REQUIREMENTS.values())
        fail("{{}} not found in the Python interpreter {{}} (Python {{}}) that runs the FootProsthesis FMU. "
             "Install them with: \\"{{}}\\" -m pip install {{}}   (or point {env} at a Python that has them)"
             .format(", ".join(missing), sys.executable, version, sys.executable, install))
    sys.path.insert(0, here)   # the footenv packed in the FMU comes first
    try:
        from footenv.fmu.worker import serve
    except Exception as exc:
        fail("cannot import the footenv code packed in the FMU ({{}}: {{}})".format(type(exc).__name__, exc))
    sys.exit(serve(int(sys.argv[1]), sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else "fmi2"))


main()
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


def platform_folder(fmi_version: int = 2) -> str:
    """The binaries folder of this machine (FMI 2.0 linux64, FMI 3.0 x86_64-linux); only
    Linux on x86-64 is built."""
    if sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64"):
        return "linux64" if fmi_version == 2 else "x86_64-linux"
    raise ValueError(f"building the FMU's native library is supported on Linux x86-64 only, not on "
                     f"{sys.platform} {platform.machine()} (it uses POSIX process and socket calls)")


def find_compiler() -> str:
    """The C compiler: $CC, else gcc, else cc on PATH."""
    for name in ([os.environ["CC"]] if os.environ.get("CC") else []) + ["gcc", "cc"]:
        found = shutil.which(name)
        if found:
            return found
    raise ValueError("building the FMU needs a C compiler: none of $CC, gcc, cc is on PATH "
                     "(on Debian/Ubuntu: apt-get install gcc)")


def _c_string(text: str) -> str:
    """A C string literal (JSON escapes are C escapes for these characters)."""
    return json.dumps(text, ensure_ascii=True)


def compile_library(out: Path, guid: str, python: str, fmi_version: int = 2) -> None:
    """Compile native/footprosthesis.c (FMI 2.0) or footprosthesis3.c (FMI 3.0) into the
    shared library ``out``; ``guid`` is the GUID (FMI 2.0) or instantiation token (FMI 3.0).
    RuntimeError when native/wire.h is not the generated header, or the compiler fails."""
    check_header()
    source = NATIVE / ("footprosthesis.c" if fmi_version == 2 else "footprosthesis3.c")
    compiler = find_compiler()
    with tempfile.TemporaryDirectory(prefix="footenv_fmu_cc_") as folder:
        config = Path(folder) / "footprosthesis_config.h"
        config.write_text(f"#define FOOT_GUID {_c_string(guid)}\n#define FOOT_PYTHON {_c_string(python)}\n"
                          f"#define FOOT_WORKER_SCRIPT {_c_string(WORKER_SCRIPT)}\n", encoding="utf-8")
        command = [compiler, "-std=gnu11", "-O2", "-Wall", "-Wextra", "-fPIC", "-shared", "-fvisibility=hidden",
                   "-I", str(NATIVE), "-I", folder, "-o", str(out), str(source)]
        run = subprocess.run(command, capture_output=True, text=True)
        if run.returncode != 0:
            raise RuntimeError(f"compiling the FMU library failed ({' '.join(command)}):\n{run.stderr}")


def _package_files():
    """(path in the FMU, file) for the footenv package's sources and data."""
    root = Path(footenv.__file__).resolve().parent
    for path in sorted(root.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix not in (".pyc", ".so", ".o"):
            yield "resources/footenv/" + path.relative_to(root).as_posix(), path


def build_fmu(out: str | Path = f"{MODEL_NAME}.fmu", python: str | None = None, fmi_version: int = 2) -> Path:
    """Write ``FootProsthesis.fmu`` to ``out`` (see :func:`fmu_destination`); return its path.

    ``python``: interpreter the FMU runs its worker with (default: this one,
    :data:`sys.executable`). ``fmi_version``: 2 (FMI 2.0) or 3 (FMI 3.0); the same
    model and worker behind either. The file appears whole or not at all. Raises
    ValueError for a bad ``out``, version, missing compiler or unsupported platform, and
    RuntimeError when the library does not compile or ``native/wire.h`` is not generated.
    """
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version = {fmi_version!r}: expected 2 or 3")
    dest = fmu_destination(out)
    binaries = platform_folder(fmi_version)
    python = python or sys.executable
    text, guid = model_description(fmi_version)
    tmp = dest.with_name(f".{dest.stem}.{os.getpid()}.tmp.fmu")
    try:
        with tempfile.TemporaryDirectory(prefix="footenv_fmu_") as folder:
            library = Path(folder) / f"{MODEL_NAME}.so"
            compile_library(library, guid, python, fmi_version)
            script = ENTRY_SCRIPT.format(requirements=repr(REQUIREMENTS), env=PYTHON_ENV, fatal=int(Status.FATAL))
            with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as fmu:
                fmu.writestr("modelDescription.xml", text)
                fmu.write(library, f"binaries/{binaries}/{MODEL_NAME}.so")
                fmu.writestr(f"resources/{WORKER_SCRIPT}", script)
                for name, path in _package_files():
                    fmu.write(path, name)
        os.replace(tmp, dest)
    finally:
        if tmp.exists():
            tmp.unlink()
    return dest


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m footenv.fmu.build", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=f"{MODEL_NAME}.fmu",
                        help=f"FMU file (.fmu) or existing folder (default: ./{MODEL_NAME}.fmu)")
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    args = parser.parse_args(argv)
    try:
        path = build_fmu(args.out, fmi_version=args.fmi_version)
    except (ValueError, RuntimeError) as exc:
        print(f"python -m footenv.fmu.build: error: {exc}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
