"""Energy return of the foot's joint springs over a load cycle (a stance, a bench cycle).

Every joint of the lumped foot is a rotary spring k_j and a damper b_j in
parallel (pymunk's ``DampedRotarySpring``), and with the laminate's hysteresis on
a friction slider of torque T_j (:mod:`footenv.physics.hysteresis`). From the joint
deformations q_j(t_i) sampled at the control steps t_0 < t_1 < … < t_n of a cycle:

    U_i = Σ_j ½·k_j·q_j(t_i)²                          spring energy at sample i
    D_i = Σ_j b_j·(q_j(t_i) − q_j(t_(i−1)))² / Δt_i     damping loss over interval i
    H_i = Σ_j T_j·|q_j(t_i) − q_j(t_(i−1))|             friction (hysteresis) loss over interval i
    W_i = U_i − U_(i−1) + D_i + H_i                     work done on the joints over interval i

    energy stored    E_in  = Σ_i max(W_i, 0)   put into the joints while the foot is loaded
    energy returned  E_out = Σ_i max(−W_i, 0)  given back by the joints while it unloads
    energy return    η = E_out / E_in

so E_in − E_out = U_n − U_0 + Σ D_i + Σ H_i: a foot that ends the cycle as it
started returns all that it stored less what its dampers and sliders dissipated,
and an undamped, frictionless one returns 100 %. W_i is summed over the whole
foot, so energy handed from one joint to another within an interval (heel to
keel) is neither stored nor returned.

The damping loss is derived from the sampled states, not integrated on the
physics substeps: D_i is the exact loss of a joint turning at the constant rate
Δq/Δt over the interval, and a lower bound otherwise (Cauchy–Schwarz:
∫q̇²dt ≥ Δq²/Δt); so is H_i (∫|q̇|dt ≥ |Δq|, exact if the joint did not
reverse within the interval). What they miss is motion faster than the sampling, i.e.
vibration above the Nyquist frequency of the control step; the test on a damped
cantilever under a slow half-sine load (tests/test_energy.py) matches the
analytic loss. Kinetic energy is not counted: at the stance's speeds it is a
small fraction of the spring energy, and it is no part of what a spring
stores. Losses outside the joints (contact, friction, the pylon servo) are
not part of the foot's energy return either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EnergyReturn:
    """Energy bookkeeping of the joint springs over one cycle; SI units."""

    stored_J: float            # E_in: work put into the joints while loading
    returned_J: float          # E_out: work the joints gave back while unloading
    damping_loss_J: float      # Σ D_i, the dampers' dissipation
    spring_energy_peak_J: float
    spring_energy_start_J: float
    spring_energy_end_J: float
    samples: int
    friction_loss_J: float | None = None   # Σ H_i, the joint friction's dissipation; None without it

    @property
    def dissipated_J(self) -> float:
        """Σ D_i + Σ H_i: what the joints' dampers and friction sliders dissipated."""
        return self.damping_loss_J + (self.friction_loss_J or 0.0)

    @property
    def energy_return(self) -> float:
        """η = E_out / E_in (a fraction; NaN if nothing was stored)."""
        return self.returned_J / self.stored_J if self.stored_J > 0.0 else float("nan")

    def to_dict(self) -> dict:
        out = dict(self.__dict__)
        out["energy_return"] = self.energy_return
        if self.friction_loss_J is None:
            del out["friction_loss_J"]       # the outputs of a foot without hysteresis, as before it
        else:
            out["dissipated_J"] = self.dissipated_J
        return out


def energy_return(time_s, joint_angles_rad, stiffness_Nm_per_rad, damping_Nms_per_rad,
                  friction_torque_Nm=None) -> EnergyReturn:
    """Energy stored in, returned by and dissipated in the joints over sampled states.

    ``time_s``: n + 1 increasing sample times [s]; ``joint_angles_rad``: (n + 1) × m
    joint deformations [rad]; ``stiffness_Nm_per_rad``: the m joint stiffnesses;
    ``damping_Nms_per_rad``: one damping coefficient for every joint, or m of them.
    See the module doc for the definitions.
    """
    t = np.asarray(time_s, dtype=float)
    q = np.asarray(joint_angles_rad, dtype=float)
    k = np.asarray(stiffness_Nm_per_rad, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"time_s: expected at least 2 sample times, got shape {t.shape}")
    if q.ndim != 2 or q.shape[0] != t.size:
        raise ValueError(f"joint_angles_rad: expected shape ({t.size}, joints), got {q.shape}")
    if k.shape != (q.shape[1],):
        raise ValueError(f"stiffness_Nm_per_rad: expected {q.shape[1]} values, got shape {k.shape}")
    b = np.broadcast_to(np.asarray(damping_Nms_per_rad, dtype=float), k.shape)
    for name, arr in (("time_s", t), ("joint_angles_rad", q), ("stiffness_Nm_per_rad", k),
                      ("damping_Nms_per_rad", b)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: NaN or inf values are not allowed")
    dt = np.diff(t)
    if np.any(dt <= 0.0):
        raise ValueError("time_s: must be strictly increasing")
    if np.any(k < 0.0) or np.any(b < 0.0):
        raise ValueError("stiffness_Nm_per_rad, damping_Nms_per_rad: must be >= 0")
    u = 0.5 * (q * q) @ k
    dq = np.diff(q, axis=0)
    loss = (dq * dq) @ b / dt
    work = np.diff(u) + loss
    friction = None
    if friction_torque_Nm is not None:
        torque = np.asarray(friction_torque_Nm, dtype=float)
        if torque.shape != k.shape or not np.all(np.isfinite(torque)) or np.any(torque < 0.0):
            raise ValueError(f"friction_torque_Nm: expected {k.size} finite values >= 0, got {torque!r}")
        friction_steps = np.abs(dq) @ torque
        work = work + friction_steps
        friction = float(np.sum(friction_steps))
    return EnergyReturn(stored_J=float(np.sum(np.clip(work, 0.0, None))),
                        returned_J=float(np.sum(np.clip(-work, 0.0, None))),
                        damping_loss_J=float(np.sum(loss)),
                        spring_energy_peak_J=float(np.max(u)),
                        spring_energy_start_J=float(u[0]), spring_energy_end_J=float(u[-1]),
                        samples=int(t.size), friction_loss_J=friction)
