"""Geometry and internal forces of the discrete inextensible, shearable Cosserat rod.

Thesis chapter 8 (eqs. 8.1–8.16, 8.21–8.29), discretised so that the rod of
:mod:`flagellum.rod.kirchhoff` is its exact limit of infinite shear stiffness
(the derivation and the reasons for each choice are in ``docs/reports/cosserat.md``):

* segments ``n = 1 … N`` carry orientations ``q1_n`` (material frame
  ``(d1, d2, d3)_n``, columns of ``R(q1_n)``), exactly as the Kirchhoff rod;
* joints ``j = 1 … N-1`` (between segments ``j`` and ``j+1``) carry their own
  tangent orientations ``q2_j`` with ``t_j = R(q2_j) e_x`` (eq. 8.24);
* centres follow from the first one by ``r_{j+1} = r_j + ℓ_j t_j`` with the
  Kirchhoff chord length ``ℓ_j = (ΔL/2)|d1_j + d1_{j+1}|``: the chord keeps the
  Kirchhoff rod's length (no stretching) and only its direction is free;
* the discrete shear strain (eq. 8.1) is ``σ_j = t_j − c_j`` with ``c_j`` the unit
  bisector of ``d1_j`` and ``d1_{j+1}`` (the direction the Kirchhoff chord would
  have); its components along the joint's midpoint frame ``d2, d3`` (the frame of
  the Kirchhoff joint, ``q_mid = sqrt(q1_{j+1} q1_j^*) q1_j``) are resisted by
  ``S_2, S_3``, and the tension ``T_j`` acts along ``t_j`` (eq. 8.12):
  ``F_j = S_2 σ_{j,2} d2 + S_3 σ_{j,3} d3 + T_j t_j``;
* ``F_j`` is the force the distal part exerts on the proximal one (the sign of the
  moment ``M``): it adds to the force on segment ``j`` and subtracts from segment ``j+1``,
  applied at the joint point ``P_j = r_j + a_j = r_{j+1} − b_j`` with arms
  ``a_j = (ΔL/2) d1_j + (ℓ_j/2) σ_j`` and ``b_j = (ΔL/2) d1_{j+1} + (ℓ_j/2) σ_j``
  (``a_j + b_j = ℓ_j t_j``: the internal forces exert no net torque); at
  ``σ = 0`` these are the Kirchhoff constraint force's arms (with ``λ = −F``);
* bending, twisting, prescribed active moments and steric forces are those of the
  Kirchhoff rod (:func:`flagellum.rod.kirchhoff.segment_forces`, called with no
  constraint force).

The axoneme (eqs. 8.14–8.16): doublets at ``R_A = r − (a_t/2) d2`` and
``R_B = r + (a_t/2) d2`` of each segment; the sliding displacement of segment
``n`` is the basal sliding ``Δ0`` plus the difference of the doublets' lengths
from the base, ``Δ_{n+1} = Δ_n + |R_{A,n+1} − R_{A,n}| − |R_{B,n+1} − R_{B,n}|``
(to first order ``a_t`` times the rotation of the cross-sections about ``d3``, the
Camalet–Jülicher sliding ``a (ψ(s) − ψ(0))`` in the unsheared limit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagellum.rotations import frames as rotation_frames
from flagellum.rotations import quaternion_product


@dataclass(frozen=True)
class ShearStiffness:
    """Shear stiffnesses ``(S_2, S_3)`` along the joint's ``d2`` and ``d3`` (force)."""

    d2: float
    d3: float

    @classmethod
    def of(cls, value: float | tuple[float, float] | list[float]) -> ShearStiffness:
        """A scalar (both directions) or a pair ``(S_2, S_3)``; each finite and > 0."""
        pair = np.broadcast_to(np.asarray(value, dtype=float), (2,)) if np.ndim(value) == 0 \
            else np.asarray(value, dtype=float)
        if pair.shape != (2,) or not np.all(np.isfinite(pair)) or not np.all(pair > 0.0):
            raise ValueError(f"shear_stiffness must be a number > 0 or a pair of them "
                             f"(S_2, S_3), in force units; got {value!r}")
        return cls(float(pair[0]), float(pair[1]))


def midpoint_quaternions(quaternions: np.ndarray) -> np.ndarray:
    """Joint orientations ``q_mid = sqrt(q_{j+1} q_j^*) q_j`` (N-1, 4) of (N, 4) orientations.

    The same midpoint as the Kirchhoff joint's (``flagellum.rod.kirchhoff``).
    """
    qa, qb = quaternions[:-1], quaternions[1:]
    conj = qa * np.array([1.0, -1.0, -1.0, -1.0])
    p = quaternion_product(qb, conj)
    p[:, 0] += 1.0
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    return quaternion_product(p, qa)


@dataclass
class CosseratGeometry:
    """Everything a configuration of the Cosserat rod determines (all lab frame).

    Attributes
    ----------
    frames : ndarray, shape (N, 3, 3)
        Segment material frames ``R(q1_n)`` (columns d1, d2, d3).
    joint_frames : ndarray, shape (N-1, 3, 3)
        Midpoint (Kirchhoff joint) frames ``R(q_mid,j)``.
    tangents : ndarray, shape (N-1, 3)
        Joint tangents ``t_j`` (unit).
    chord_lengths : ndarray, shape (N-1,)
        ``ℓ_j`` (length).
    shear : ndarray, shape (N-1, 3)
        Shear strain ``σ_j = t_j − c_j`` (dimensionless).
    positions : ndarray, shape (N, 3)
        Segment centres (length).
    """

    frames: np.ndarray
    joint_frames: np.ndarray
    tangents: np.ndarray
    chord_lengths: np.ndarray
    shear: np.ndarray
    positions: np.ndarray

    @property
    def shear_components(self) -> np.ndarray:
        """``σ_j`` along the joint's ``(d1, d2, d3)`` (N-1, 3)."""
        return np.einsum("jka,jk->ja", self.joint_frames, self.shear)


def place(first_position: np.ndarray, quaternions: np.ndarray,
          tangent_quaternions: np.ndarray, spacing: float) -> CosseratGeometry:
    """The geometry of the rod from its first centre and its two sets of orientations.

    Parameters
    ----------
    first_position : ndarray, shape (3,)
        ``r_1`` (length).
    quaternions : ndarray, shape (N, 4)
        Segment orientations ``q1_n``.
    tangent_quaternions : ndarray, shape (N-1, 4)
        Joint tangent orientations ``q2_j`` (``t_j = R(q2_j) e_x``).
    spacing : float
        ``ΔL`` (length).

    Returns
    -------
    CosseratGeometry
    """
    frames = rotation_frames(np.ascontiguousarray(quaternions))
    joint_frames = rotation_frames(midpoint_quaternions(quaternions))
    tangents = rotation_frames(np.ascontiguousarray(tangent_quaternions))[:, :, 0]
    d1 = frames[:, :, 0]
    chord = d1[:-1] + d1[1:]
    norm = np.linalg.norm(chord, axis=1)
    lengths = 0.5 * spacing * norm
    shear = tangents - chord / norm[:, None]
    positions = np.empty((quaternions.shape[0], 3))
    positions[0] = first_position
    positions[1:] = first_position + np.cumsum(lengths[:, None] * tangents, axis=0)
    return CosseratGeometry(frames, joint_frames, tangents, lengths, shear, positions)


def joint_forces(geometry: CosseratGeometry, tension: np.ndarray,
                 stiffness: ShearStiffness) -> np.ndarray:
    """Internal force ``F_j = S_2 σ_2 d2 + S_3 σ_3 d3 + T_j t_j`` (N-1, 3) of each joint (8.12)."""
    comp = geometry.shear_components
    jf = geometry.joint_frames
    return (stiffness.d2 * comp[:, 1:2] * jf[:, :, 1] + stiffness.d3 * comp[:, 2:3] * jf[:, :, 2]
            + tension[:, None] * geometry.tangents)


def add_joint_forces(geometry: CosseratGeometry, forces: np.ndarray, spacing: float,
                     force_torque: np.ndarray) -> None:
    """Add the joint forces ``F_j`` (N-1, 3) and their torques to ``force_torque`` (N, 6).

    ``+F_j`` at arm ``a_j`` on segment ``j``, ``−F_j`` at arm ``−b_j`` on segment ``j+1``.
    """
    d1 = geometry.frames[:, :, 0]
    half_shear = 0.5 * geometry.chord_lengths[:, None] * geometry.shear
    arm_before = 0.5 * spacing * d1[:-1] + half_shear
    arm_after = 0.5 * spacing * d1[1:] + half_shear
    force_torque[:-1, :3] += forces
    force_torque[1:, :3] -= forces
    force_torque[:-1, 3:] += np.cross(arm_before, forces)
    force_torque[1:, 3:] += np.cross(arm_after, forces)


def add_joint_moments(moments: np.ndarray, force_torque: np.ndarray) -> None:
    """Add lab-frame joint moments ``M_j`` (N-1, 3): ``+M_j`` on segment ``j``, ``−M_j`` on j+1."""
    force_torque[:-1, 3:] += moments
    force_torque[1:, 3:] -= moments


def sliding_displacement(geometry: CosseratGeometry, axoneme_diameter: float,
                         basal_sliding: float) -> np.ndarray:
    """Sliding displacement ``Δ_n`` (N,) of the two doublets at every segment (length).

    ``Δ_1 = Δ0`` and ``Δ_{n+1} = Δ_n + |R_{A,n+1} − R_{A,n}| − |R_{B,n+1} − R_{B,n}|``
    with ``R_{A,B} = r ∓ (a_t/2) d2`` (eq. 8.16; see the module docstring).
    """
    offset = 0.5 * axoneme_diameter * geometry.frames[:, :, 1]
    ra = geometry.positions - offset
    rb = geometry.positions + offset
    step = (np.linalg.norm(np.diff(ra, axis=0), axis=1)
            - np.linalg.norm(np.diff(rb, axis=0), axis=1))
    out = np.empty(geometry.positions.shape[0])
    out[0] = basal_sliding
    out[1:] = basal_sliding + np.cumsum(step)
    return out


def segment_tangents(geometry: CosseratGeometry) -> np.ndarray:
    """Centreline tangent at each segment (N, 3): the unit mean of its joints' tangents."""
    t = geometry.tangents
    out = np.empty((t.shape[0] + 1, 3))
    out[0] = t[0]
    out[-1] = t[-1]
    out[1:-1] = t[:-1] + t[1:]
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def active_joint_moments(geometry: CosseratGeometry, active_force: np.ndarray,
                         axoneme_diameter: float, spacing: float) -> np.ndarray:
    """Lab-frame joint moments ``M^a_j`` (N-1, 3) of the motors' sliding force.

    The moment density of segment ``n`` is ``m^a_n = a_t f^a_n t_n × d2_n`` (eq. 8.14,
    force × length per length); ``M^a`` is its integral from the free tip,
    ``M^a_j = −ΔL Σ_{n > j} m^a_n``, so that ``∂M^a/∂s = m^a`` and ``M^a(L) = 0``; the
    basal end carries the reaction of the motors' total force (the basal body holds
    the doublets together at ``Δ = Δ0``), and the rod as a whole feels no net torque.
    """
    t = segment_tangents(geometry)
    density = axoneme_diameter * active_force[:, None] * np.cross(t, geometry.frames[:, :, 1])
    tail = np.cumsum(density[::-1], axis=0)[::-1]  # Σ_{m ≥ n}
    return -spacing * tail[1:]
