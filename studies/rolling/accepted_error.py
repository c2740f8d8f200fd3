"""What the published solver leaves behind per step, out of the beat plane and in roll.

For every step of the replica (``method = "reference"``) from the straight rod, the
accepted iterate ``X_acc`` is compared with the converged solution ``X*`` of the *same*
step (the same history; solved from ``X_acc`` to 1e-12 by our Broyden on the full
Jacobian). Reported per step, against the tolerance:

* ``roll``: the accepted error's rigid roll, the mean over segments of
  ``(u_acc − u*) · ê`` (rad; ``ê`` the filament's chord, tail to head);
* ``out``: its largest out-of-plane rotation ``|(u_acc − u*)_{x,y}|`` minus the roll part
  (rad), and ``dz``: the largest out-of-plane position error ``|z_acc − z*|`` (length);
* ``inplane``: the largest in-plane position error (length), for scale.

And where the iteration's out-of-plane motion comes from: every update
``ΔX = −J₀⁻¹ f − Σ C_i (D_i · f)`` is split into ``−J₀⁻¹ f_in`` (the approximate
Jacobian's coupling of the *in-plane* residuals — position x, y and rotation about z —
into out-of-plane increments; zero for a Jacobian that respects the beat plane's mirror
symmetry), ``−J₀⁻¹ f_out`` (its response to the out-of-plane residuals) and the Broyden
corrections ``−Σ C_i (D_i · f)``; their roll parts are summed per step.

Usage::

    PYTHONPATH=src python studies/rolling/accepted_error.py CONFIG.toml STEPS \
        [--every N] [--tolerance TOL] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from flagellum.config import config_from_dict, load_config
from flagellum.problem import build_stepper, initial_state
from flagellum.solver.broyden import bad_broyden
from flagellum.solver.jacobian import InverseJacobian, approximate_jacobian


def _split(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Residual rows out of the plane z = 0 (position z, rotation x, y) and the others."""
    out = np.zeros(6 * n, dtype=bool)
    out[2:3 * n:3] = True
    out[3 * n::3] = True
    out[3 * n + 1::3] = True
    return out, ~out


def study(cfg, steps: int, every: int = 1) -> dict:
    """Per-step numbers (see the module docstring) of ``steps`` steps of ``cfg``."""
    stepper = build_stepper(cfg)
    if not hasattr(stepper, "observer"):
        raise SystemExit('the configuration must have [solver] method = "reference"')
    n = cfg.filament.segments
    rows_out, rows_in = _split(n)
    dt = cfg.dt
    state = initial_state(cfg)
    parts = np.zeros(3)
    axis = np.zeros(3)

    def roll_of(v: np.ndarray) -> float:
        return float(np.mean(v[3:3 + 3 * n].reshape(n, 3) @ axis))

    def observer(x, f, g, dx, solve):  # noqa: ARG001
        f_in = np.where(rows_in, f, 0.0)
        a = -solve(f_in)
        b = -g - a
        c = dx - a - b
        parts[0] += roll_of(a)
        parts[1] += roll_of(b)
        parts[2] += roll_of(c)

    stepper.observer = observer
    rows = []
    cumulative = 0.0
    for k in range(steps):
        chord = state.positions[-1] - state.positions[0]
        axis[:] = chord / np.linalg.norm(chord)
        parts[:] = 0.0
        new, report = stepper.advance(state, (k + 1) * dt)
        x_acc = np.concatenate([new.positions[0], new.increments.ravel(),
                                new.constraint_forces.ravel()])
        r = stepper.residual
        pos_acc = new.positions.copy()
        mobility = r.hydrodynamics.mobility(pos_acc, r.tangents)
        jac = approximate_jacobian(r, x_acc, mobility)
        c = r.coefficients
        inv = InverseJacobian.factorise(jac, c.beta * c.step)
        sol = bad_broyden(r, x_acc, inv, 1e-12, 300)
        r.configure(sol.solution)
        pos_star = r.positions.copy()
        e = x_acc - sol.solution
        eu = e[3:3 + 3 * n].reshape(n, 3)
        roll = float(np.mean(eu @ axis))
        perp = eu[:, :2] - np.outer(eu @ axis, axis)[:, :2]
        cumulative += roll
        if k % every == 0 or k == steps - 1:
            rows.append({
                "step": k + 1,
                "iterations": report.iterations,
                "converged_solve": bool(sol.converged),
                "roll": roll,
                "cumulative_roll": cumulative,
                "out": float(np.abs(perp).max()),
                "dz": float(np.abs(pos_acc[:, 2] - pos_star[:, 2]).max()),
                "inplane": float(np.abs(pos_acc[:, :2] - pos_star[:, :2]).max()),
                "z": float(np.abs(pos_acc[:, 2]).max()),
                "roll_jacobian_coupling": float(parts[0]),
                "roll_jacobian_out": float(parts[1]),
                "roll_broyden": float(parts[2]),
            })
        state = new
    return {"tolerance": cfg.solver.tolerance, "dt": dt, "steps": steps, "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", type=Path)
    ap.add_argument("steps", type=int)
    ap.add_argument("--every", type=int, default=1, help="keep every n-th step's row")
    ap.add_argument("--tolerance", type=float, help="override [solver] tolerance")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    cfg = load_config(args.config)
    if args.tolerance is not None:
        d = cfg.to_dict()
        d["solver"]["tolerance"] = args.tolerance
        cfg = config_from_dict(d)
    out = study(cfg, args.steps, args.every)
    rows = out["rows"]
    print(f"tolerance {out['tolerance']:g}, dt {out['dt']:g}, {args.steps} steps")
    print(" step its   roll        cum.roll    out         dz          in-plane    z"
          "           coupling    J0(out)     Broyden")
    for r in rows:
        print(f"{r['step']:5d} {r['iterations']:3d}  {r['roll']:+.3e}  "
              f"{r['cumulative_roll']:+.3e}  {r['out']:.3e}  {r['dz']:.3e}  "
              f"{r['inplane']:.3e}  {r['z']:.3e}  {r['roll_jacobian_coupling']:+.3e}  "
              f"{r['roll_jacobian_out']:+.3e}  {r['roll_broyden']:+.3e}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
