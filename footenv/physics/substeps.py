"""A step of the model as equal substeps, with the contacts read on a few of them.

Reading a contact costs a Python callback, which dominates the cost of a substep; so only
``samples`` substeps of a step, evenly spread and ending with the last, run with the
callbacks on, and the others run straight inside Chipmunk (``cpSpaceStep``), without
pymunk's ``Space.step`` bookkeeping, which has nothing to do inside a step (no shapes added
or removed, no post-step callbacks). The first substep is always pymunk's own step, for its
checks.
"""

from __future__ import annotations

from pymunk._chipmunk_cffi import lib as _chipmunk

from .sensing import ContactReader

_cp_space_step = _chipmunk.cpSpaceStep


def sampled_substeps(n_sub: int, samples: int | None) -> list[int]:
    """Indices of the substeps whose impulses are read: ``samples`` of them, evenly spread
    and ending with the last one; all of them if None."""
    if samples is None:
        return list(range(n_sub))
    every = max(1, n_sub // samples)
    count = min(samples, n_sub)
    return [n_sub - 1 - every * k for k in range(count - 1, -1, -1)]


def advance(space, n: int, dt: float) -> None:
    """``n`` substeps of ``dt`` straight into Chipmunk."""
    cp_step, ptr = _cp_space_step, space._space
    for _ in range(n):
        cp_step(ptr, dt)


def run_substeps(space, contacts: ContactReader, servo, n_sub: int, dt: float,
                 samples: int | None) -> tuple[float, int]:
    """``n_sub`` substeps of ``dt``, the contacts read on the sampled ones; returns the servo's
    impulse summed over the sampled substeps [N·m·s] (0 without a servo) and their count."""
    servo_impulse = 0.0
    reads = sampled_substeps(n_sub, samples)
    sampled = len(reads)
    contacts.read(reads[0] == 0)
    space.step(dt)    # pymunk's own step once: its checks and bookkeeping
    if reads[0] == 0:
        if servo is not None:
            servo_impulse += servo.impulse
        reads = reads[1:]
    done = 1
    for r in reads:
        if r > done:
            contacts.read(False)
            advance(space, r - done, dt)
        contacts.read(True)
        advance(space, 1, dt)
        if servo is not None:
            servo_impulse += servo.impulse
        done = r + 1
    return servo_impulse, sampled
