"""The shape of the flagellum in every frame (its geometry and signed curvature): the second
and third stages of the analysis.

:func:`frame_geometry` fits the centrelines and computes their Frenet curvature and
torsion and (3D) beat plane; :func:`signed_curvature` chooses the signed curvature
field that the POD and spectra decompose (material Omega3, the beat-plane projection
or the 2D signed curvature) and which of its columns are reliable. Both are computed
on every frame of the record and then cut to the analysed window with ``take``.
:func:`shape_statistics` summarises curvature and torsion over the window.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagellum.analysis import geometry as geo
from flagellum.analysis.trajectory import Trajectory

__all__ = [
    "END_MARGIN",
    "TORSION_FREE_LEVEL",
    "FrameGeometry",
    "ShapeStatistics",
    "SignedCurvature",
    "frame_geometry",
    "shape_statistics",
    "signed_curvature",
]

#: Fraction of the length at each end left out of noisy or tracked curvature fields.
END_MARGIN = 0.1
#: ``|tau| < TORSION_FREE_LEVEL * mean(kappa)`` counts as torsion-free.
TORSION_FREE_LEVEL = 0.25


@dataclass(frozen=True)
class FrameGeometry:
    """Fitted centrelines and their Frenet invariants, one row per frame.

    Attributes
    ----------
    centreline : geometry.Centreline
        Centrelines sampled evenly in arclength, N points (length units).
    kappa : ndarray, shape (T, N)
        Frenet curvature, inverse length.
    tau : ndarray, shape (T, N) or None
        Regularised torsion, inverse length (None for 2D data).
    plane : geometry.BeatPlane or None
        Per-frame beat plane (3D only).
    angle : ndarray, shape (T, N) or None
        Tangent angle in the beat (or image) plane, rad; computed by :meth:`take`
        (None on the geometry of all frames).
    """

    centreline: geo.Centreline
    kappa: np.ndarray
    tau: np.ndarray | None
    plane: geo.BeatPlane | None
    angle: np.ndarray | None = None

    @property
    def interior(self) -> np.ndarray:
        """Mask of the samples farther than 10 % of the length from both ends, shape (N,)."""
        return geo.interior_mask(self.centreline.s)

    def take(self, frames: slice) -> FrameGeometry:
        """The geometry of the analysed frames, with their tangent angle."""
        cl = self.centreline.take(frames)
        plane = None
        if self.plane is not None:
            p = self.plane
            plane = geo.BeatPlane(p.centroid[frames], p.axes[frames], p.sigma[frames],
                                  p.degenerate[frames])
        tau = None if self.tau is None else self.tau[frames]
        return FrameGeometry(cl, self.kappa[frames], tau, plane, geo.tangent_angle(cl, plane))


@dataclass(frozen=True)
class SignedCurvature:
    """The signed curvature field that POD and spectra decompose.

    Attributes
    ----------
    values : ndarray, shape (T, M)
        Signed curvature (inverse length) of the reliable columns.
    s : ndarray, shape (M,)
        Arclength of those columns.
    source : str
        ``"material Omega3"``, ``"beat-plane projection"`` or ``"2D signed curvature"``.
    omega : ndarray, shape (T, P-1, 3) or None
        Material twist and curvatures (Omega1, Omega2, Omega3), when orientations exist.
    s_omega : ndarray or None
        Arclength of the columns of ``omega``.
    columns : slice or ndarray of bool
        Columns of the full field kept in ``values`` (ends left out for noisy or
        tracked data).
    notes : tuple of str
        Notes for the report.
    """

    values: np.ndarray
    s: np.ndarray
    source: str
    omega: np.ndarray | None
    s_omega: np.ndarray | None
    columns: slice | np.ndarray
    notes: tuple[str, ...] = ()

    def take(self, frames: slice) -> SignedCurvature:
        """The field of the analysed frames."""
        omega = None if self.omega is None else self.omega[frames]
        return SignedCurvature(self.values[frames], self.s, self.source, omega,
                               self.s_omega, self.columns, self.notes)


@dataclass(frozen=True)
class ShapeStatistics:
    """Curvature and torsion over the analysed window (interior samples).

    Attributes
    ----------
    mean_curvature : float
        Mean Frenet curvature, inverse length.
    mean_abs_torsion, torsion_sign_balance, torsion_free_fraction : float or None
        Mean ``|tau|`` (inverse length), ``sum tau / sum |tau|``, and the fraction
        of samples with ``|tau| < 0.25 mean(kappa)``; None for 2D data.
    """

    mean_curvature: float
    mean_abs_torsion: float | None
    torsion_sign_balance: float | None
    torsion_free_fraction: float | None


def frame_geometry(traj: Trajectory, exact: bool, n_points: int | None = None,
                   smoothing: float = 1.0, torsion_eps: float = 0.05) -> FrameGeometry:
    """Centrelines, Frenet curvature and torsion, and beat plane of every frame.

    Parameters
    ----------
    traj : Trajectory
        Positions, shape (T, P, D).
    exact : bool
        The positions are exact: interpolate them (noise 0) instead of smoothing an
        estimated noise. For strongly bent 3D beats of a simulation the noise estimate
        of the discrete chain reaches the smoothing threshold (2-5e-5 against 2e-5
        for N = 50), so it must not decide for exact data.
    n_points : int, optional
        Samples per centreline (default max(P, 20)).
    smoothing : float
        Multiplier of the spline smoothing budget.
    torsion_eps : float
        Torsion regularisation (see :mod:`flagellum.analysis.geometry`).
    """
    cl = geo.fit_centreline(traj.position, n_points=n_points, smoothing=smoothing,
                            noise=0.0 if exact else None)
    kappa, tau = geo.frenet(cl, torsion_eps=torsion_eps)
    plane = geo.beat_plane(cl.r) if traj.ndim == 3 else None
    return FrameGeometry(cl, kappa, tau, plane)


def _drive_direction(attrs: dict) -> int | None:
    value = attrs.get("drive_direction")
    try:
        return int(np.asarray(value).ravel()[0]) if value is not None else None
    except (TypeError, ValueError):
        return None


def signed_curvature(traj: Trajectory, geometry: FrameGeometry,
                     tracked: bool) -> SignedCurvature:
    """The signed curvature of every frame and its reliable columns.

    Material Omega3 when orientations exist and the driving is along d3
    (``drive_direction = 2``), else the curvature of the projection on the beat plane
    (3D) or the 2D signed curvature. For smoothed noisy data (except Omega3) and for
    tracked centrelines the outer :data:`END_MARGIN` of the length at each end is
    left out.

    Parameters
    ----------
    traj : Trajectory
        The input (its quaternions and ``drive_direction`` attribute).
    geometry : FrameGeometry
        :func:`frame_geometry` of the same frames.
    tracked : bool
        The centrelines come from ``flagellum track``.
    """
    cl, plane = geometry.centreline, geometry.plane
    notes: list[str] = []
    omega = s_omega = None
    if traj.quaternion is not None:
        # noisy positions (the fit smoothed them): do not let their spacing noise into Omega
        omega, s_omega = geo.material_curvatures(traj.quaternion, traj.position,
                                                 mean_spacing=cl.smoothed)
    if omega is not None and _drive_direction(traj.attrs) == 2:
        values, s, source = omega[..., 2], s_omega, "material Omega3"
    elif traj.ndim == 3:
        values, s, source = geo.projected_curvature(cl, plane.normal), cl.s, \
            "beat-plane projection"
        if omega is not None:
            notes.append("orientations present but the driving is not along d3 "
                         "(drive_direction != 2): POD uses the beat-plane projection")
    else:
        values, s, source = geo.signed_curvature_2d(cl), cl.s, "2D signed curvature"
    columns: slice | np.ndarray = slice(None)
    if cl.smoothed and source != "material Omega3":
        # curvature of a smoothed noisy curve is unreliable near its ends
        columns = geo.interior_mask(s, END_MARGIN)
        notes.append(
            f"noisy data (estimated noise {cl.noise:.3g}): the outer "
            f"{END_MARGIN:.0%} of the length at each end is left out of the "
            "decomposed curvature fields"
        )
    elif tracked:
        # a tracked centreline is smooth (the tracker fitted it) but its ends are not:
        # the head blob hides the first microns and the tail tip is found from where the
        # line fades; on rendered videos their curvature errors reach the signal's size
        columns = geo.interior_mask(s, END_MARGIN)
        notes.append(
            f"tracked centrelines: the outer {END_MARGIN:.0%} of the length at each end "
            "(head and tail tip, where the tracker's curvature is least reliable) is left "
            "out of the decomposed curvature fields"
        )
    return SignedCurvature(values[:, columns], s[columns], source, omega, s_omega, columns,
                           tuple(notes))


def shape_statistics(geometry: FrameGeometry) -> ShapeStatistics:
    """Mean curvature and torsion statistics over the interior of the analysed frames."""
    inner = geometry.interior
    kappa, tau = geometry.kappa[:, inner], geometry.tau
    mean_kappa = float(np.mean(kappa))
    if tau is None:
        return ShapeStatistics(mean_kappa, None, None, None)
    tau = tau[:, inner]
    tot = np.sum(np.abs(tau))
    return ShapeStatistics(
        mean_curvature=mean_kappa,
        mean_abs_torsion=float(np.mean(np.abs(tau))),
        torsion_sign_balance=float(np.sum(tau) / tot) if tot > 0 else 0.0,
        torsion_free_fraction=float(np.mean(np.abs(tau) < TORSION_FREE_LEVEL * mean_kappa)),
    )
