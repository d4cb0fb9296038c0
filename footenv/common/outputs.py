"""Output files of the command line: checked before the run, written atomically.

Every command that writes files declares them once with :class:`Outputs`
before doing any work. The check refuses, naming the option and the path:

* an output that is a directory, or whose folder does not exist or is not
  writable, or an existing output file that is not writable;
* an output that exists and is not a regular file (a FIFO, a device node, a
  socket), also behind a symlink: replacing it would remove the node, and
  writing into it could block or reach a device;
* an output that is the same file as an input (``--data``, ``--design``,
  ``--curves``) or as another output, comparing resolved paths (symlinks
  followed) and, for existing files, the file itself (hard links);
* a name without an allowed suffix where the format comes from the suffix.

Every output written through :class:`Outputs` is announced on stdout in one line,
``wrote FILE`` (once per file), unless the command runs ``--quiet``: a run never
leaves a file behind without saying so.

Writing goes through :func:`atomic_target`: the data is written to a temporary
file next to the destination and renamed over it, so the destination holds the
old file or the whole new one, never a part (an interrupted run leaves earlier
outputs intact); it too refuses a destination that is not a regular file. An existing file keeps its permission bits; a new file gets
the usual ``0666`` less the umask. A symlink keeps pointing where it did: its
target is replaced, not the link.
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
import sys
import tempfile
from pathlib import Path
from typing import Iterator

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def resolve(path: str | os.PathLike) -> Path:
    """The file a path names, symlinks followed (also a dangling link's target)."""
    return Path(os.path.realpath(os.fspath(path)))


@contextlib.contextmanager
def atomic_target(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``'s file.

    The temporary file is in the destination's folder and ends with the same
    suffix (so writers that pick the format from the name still work). On an
    exception, Ctrl-C included, the temporary file is removed and the
    destination is left as it was."""
    target = resolve(path)
    _refuse_non_regular(os.fspath(path), target)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=f".tmp{target.suffix}")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        try:
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except FileNotFoundError:
            mode = 0o666 & ~_umask()
        os.chmod(tmp_path, mode)
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) atomically to ``path``."""
    with atomic_target(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json(path: str | os.PathLike, data) -> Path:
    """Write ``data`` as JSON atomically (NaN and inf refused: they are not JSON)."""
    try:
        text = json.dumps(data, indent=2, allow_nan=False) + "\n"
    except ValueError as exc:
        raise ValueError(f"{path}: the results hold a non-finite number ({exc})") from None
    return write_text(path, text)


class Outputs:
    """The output files of one command run, checked when created.

    ``outputs`` maps an option name (``"--json"``) to ``(path, suffixes)``,
    ``suffixes`` None for any name; ``inputs`` maps option names to input paths
    (entries that are None, or not existing files, such as a shipped design's
    name, are skipped). Each file written is announced (:meth:`report`) unless
    ``quiet``; ``announce=False`` leaves it to the command (which says more)."""

    def __init__(self, outputs: dict[str, tuple], inputs: dict[str, object] | None = None,
                 quiet: bool = False, announce: bool = True):
        self.paths: dict[str, Path] = {}
        self.quiet = bool(quiet) or not announce
        self._reported: set[str] = set()
        seen: dict[Path, str] = {}
        input_files = {}
        for flag, path in (inputs or {}).items():
            if path is not None and os.path.isfile(os.fspath(path)):
                input_files[flag] = (str(path), resolve(path))
        for flag, (path, suffixes) in outputs.items():
            if path is None:
                continue
            target = check_output(flag, path, suffixes)
            for other_flag, (other_path, other) in input_files.items():
                if _same_file(target, other):
                    raise ValueError(f"{flag} {path}: is the input {other_flag} {other_path}; "
                                     "writing it would destroy the input, give another file name")
            for other, other_flag in seen.items():
                if _same_file(target, other):
                    raise ValueError(f"{flag} {path}: is also the {other_flag} output; "
                                     "give each output its own file name")
            seen[target] = flag
            self.paths[flag] = Path(path)

    def __contains__(self, flag: str) -> bool:
        return flag in self.paths

    def path(self, flag: str) -> Path:
        """The path given for the ``flag`` output (as given, not resolved)."""
        return self.paths[flag]

    def write_json(self, flag: str, data, note: str = "") -> Path | None:
        """Write ``data`` as JSON to the ``flag`` output, if it was given."""
        if flag not in self.paths:
            return None
        path = write_json(self.paths[flag], data)
        self.report(path, note)
        return path

    @contextlib.contextmanager
    def target(self, flag: str, note: str = "") -> Iterator[Path]:
        """A temporary path for the ``flag`` output, renamed over it on success (and reported)."""
        with atomic_target(self.paths[flag]) as tmp:
            yield tmp
        self.report(self.paths[flag], note)

    def report(self, path: str | os.PathLike, note: str = "") -> None:
        """Print ``wrote PATH[ (note)]`` on stdout, once per path, unless quiet. For files a
        command writes itself (a sweep's table, a second figure beside the first)."""
        key = os.fspath(path)
        if self.quiet or key in self._reported:
            return
        self._reported.add(key)
        print(f"wrote {key}" + (f" ({note})" if note else ""), file=sys.stdout, flush=True)


def _same_file(a: Path, b: Path) -> bool:
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


_KINDS = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def _refuse_non_regular(text: str, target: Path, flag: str = "") -> None:
    """ValueError if ``target`` exists and is neither a regular file nor absent."""
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):     # directories are refused by the callers
        return
    kind = next((name for test, name in _KINDS if test(mode)), "not a regular file")
    via = f" (through the symlink to {target})" if os.path.islink(text) else ""
    prefix = f"{flag} " if flag else ""
    raise ValueError(f"{prefix}{text}: is {kind}{via}; outputs are written only to regular files, "
                     "give a file name")


def check_output(flag: str, path, suffixes=None) -> Path:
    """Refuse an output path that cannot be written (see the module doc); returns
    the resolved destination."""
    text = os.fspath(path)
    if not text.strip():
        raise ValueError(f"{flag} {text!r}: empty file name")
    given = Path(text)
    target = resolve(text)
    if suffixes is not None and given.suffix.lower() not in suffixes:
        raise ValueError(f"{flag} {text}: expected a file ending in {' or '.join(suffixes)}")
    if target.is_dir():
        raise ValueError(f"{flag} {text}: is a directory; give a file name")
    _refuse_non_regular(text, target, flag)
    folder = target.parent
    if not folder.is_dir():
        raise ValueError(f"{flag} {text}: folder {given.parent} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"{flag} {text}: folder {given.parent} is not writable (permission denied)")
    if target.exists() and not os.access(target, os.W_OK):
        raise ValueError(f"{flag} {text}: the file exists and is not writable (permission denied)")
    return target
