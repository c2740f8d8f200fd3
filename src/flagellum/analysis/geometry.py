"""Frame-independent shape of a centreline: arclength, curvatures, torsion, beat plane.

All functions work on whole trajectories: arrays of shape (T, P, D) (T frames,
P points from head to tail, D = 2 or 3 components). Nothing here depends on the
frame of reference: curvature, torsion and the material curvatures are
invariant under rigid rotations and translations of the data.

Centreline fitting
------------------
Each frame is fitted by a parametric quintic spline in its chord-length
parameter (degree 5, so that the third derivative needed by the torsion is
continuous). The positional noise is first estimated from the residuals of
local polynomial fits (:func:`estimate_noise`): exact data (simulations) are
interpolated, noisy data (microscopy) are fitted by penalised regression
splines whose penalty is chosen by generalised cross-validation. The spline is
then sampled at points evenly spaced in arclength, which also removes uneven
point spacing.

Torsion regularisation
----------------------
Frenet torsion ``tau = (r' x r'') . r''' / |r' x r''|**2`` is undefined where the
curvature vanishes (straight pieces, inflection points of a planar wave). We use
the Tikhonov-regularised form ::

    tau_reg = (r' x r'') . r''' / (|r' x r''|**2 + (eps * |r'|**3)**2)
            = tau * kappa**2 / (kappa**2 + eps**2),

with ``eps = torsion_eps * median(kappa)`` (default ``torsion_eps = 0.05``, the
median taken over the interior 80 % of all frames). The damping factor
``kappa**2/(kappa**2+eps**2)`` exceeds 0.995 wherever ``kappa > 14 eps`` (i.e.
wherever the curvature is more than 70 % of its median), and torsion goes
smoothly to zero, instead of blowing up, where ``kappa << eps``. A straight
piece is thus given zero torsion, the natural limit for nearly planar waveforms;
the torsion spikes of a rolling-planar beat at its inflection points (thesis
fig. 4.10) survive, with their sign, but with bounded height.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numba
import numpy as np
from scipy.interpolate import BSpline, make_splprep
from scipy.stats import chi2

from flagellum.rotations import quaternion_product, quaternion_to_matrix

__all__ = [
    "BeatPlane",
    "Centreline",
    "arclength",
    "beat_plane",
    "estimate_noise",
    "fit_centreline",
    "frenet",
    "interior_mask",
    "material_curvatures",
    "projected_curvature",
    "segment_spacing",
    "signed_curvature_2d",
    "tangent_angle",
]


def segment_spacing(quaternion: np.ndarray, position: np.ndarray) -> np.ndarray:
    """Segment length ``ΔL`` of every joint, inverted from the "robot arm".

    The simulator places the centres by ``r_{n+1} − r_n = (ΔL/2)(t_n + t_{n+1})``
    (``t = d1``, the tangent), so the centre-to-centre distance is ``ΔL cos(φ/2)``
    (``φ`` the angle between the tangents), not ``ΔL``. This returns the
    least-squares ``ΔL = 2 Δr·(t_n + t_{n+1}) / |t_n + t_{n+1}|²``, exact on
    simulator data and the projection of ``Δr`` on the mean tangent otherwise.

    Parameters
    ----------
    quaternion : ndarray, shape (T, P, 4)
        Orientations (w, x, y, z).
    position : ndarray, shape (T, P, 3)
        Segment centres (length).

    Returns
    -------
    ndarray, shape (T, P-1)
        ``ΔL`` of each joint (length).
    """
    tangent = quaternion_to_matrix(quaternion)[..., :, 0]
    mean = tangent[:, 1:] + tangent[:, :-1]
    step = np.diff(np.asarray(position, dtype=float), axis=1)
    return 2.0 * np.sum(step * mean, axis=-1) / np.sum(mean * mean, axis=-1)


def material_curvatures(
    quaternion: np.ndarray, position: np.ndarray, mean_spacing: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Material curvatures and twist (Omega1, Omega2, Omega3) from segment orientations.

    Between consecutive segments n and n+1 the relative rotation
    ``R_n^T R_{n+1} = exp([theta]_x)`` has rotation vector ``theta = θ e`` (``|e| = 1``,
    components in the material frame, the same in both frames). The strain is the
    simulator's own discrete one (:func:`flagellum.rod.kirchhoff.joint_strains`,
    ``vec[2 q_mid^* (q_{n+1} − q_n)] / ΔL``), which for that rotation is

        Omega = (4 / ΔL) sin(θ / 4) e,

    with ``ΔL`` the segment length of :func:`segment_spacing`. On simulator data
    this is exactly the strain the rod's moments were computed from. (The earlier
    ``θ / |r_{n+1} − r_n|`` read Omega high by ``≈ κ²ΔL²/12 − …``: 0.14 % at
    κ = 5/L, 5 % at κ = 30/L for N = 50.) For a smooth curve sampled at spacing
    ``ΔL`` it is thesis eq. (3.6), ``Omega_a = d(d_b)/ds . d_c``, at the midpoints,
    to second order.

    Parameters
    ----------
    quaternion, position : ndarray, shape (T, P, 4) and (T, P, 3)
        As for :func:`segment_spacing`.
    mean_spacing : bool
        Divide by the time average of each joint's ``ΔL`` instead of the frame's
        own: for noisy positions of an inextensible filament, whose spacing noise
        would otherwise go straight into Omega.

    Returns
    -------
    omega : ndarray, shape (T, P-1, 3)
        (Omega1 twist, Omega2, Omega3) in inverse length units.
    s_mid : ndarray, shape (P-1,)
        Time-averaged arclength of the midpoints (``Σ ΔL``), measured from the head
        centre.
    """
    q = np.asarray(quaternion, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    conj = q[:, :-1].copy()
    conj[..., 1:] *= -1
    rel = quaternion_product(conj, q[:, 1:])
    rel = rel * np.where(rel[..., :1] < 0, -1.0, 1.0)
    vnorm = np.linalg.norm(rel[..., 1:], axis=-1)  # sin(θ/2)
    angle = 2.0 * np.arctan2(vnorm, rel[..., 0])
    with np.errstate(invalid="ignore", divide="ignore"):
        # 4 sin(θ/4) / sin(θ/2) → 2 as θ → 0
        scale = np.where(vnorm > 1e-15, 4.0 * np.sin(0.25 * angle) / np.maximum(vnorm, 1e-300),
                         2.0)
    strain = rel[..., 1:] * scale[..., None]  # ΔL · Omega
    seg = segment_spacing(q, position)
    if mean_spacing:
        seg = np.broadcast_to(seg.mean(axis=0), seg.shape)
    omega = strain / seg[..., None]
    s_nodes = np.concatenate([[0.0], np.cumsum(seg.mean(axis=0))])
    return omega, 0.5 * (s_nodes[1:] + s_nodes[:-1])


# ----------------------------------------------------------------------------- fitting


def arclength(position: np.ndarray) -> np.ndarray:
    """Cumulative chord length along each centreline.

    Parameters
    ----------
    position : ndarray, shape (T, P, D)

    Returns
    -------
    ndarray, shape (T, P)
        Distance from the first point along the polygon, 0 at the head.
    """
    seg = np.linalg.norm(np.diff(np.asarray(position, dtype=float), axis=1), axis=-1)
    return np.concatenate([np.zeros(seg.shape[:1] + (1,)), np.cumsum(seg, axis=1)], axis=1)


def estimate_noise(
    position: np.ndarray, window: int = 11, degree: int = 5, max_frames: int = 64
) -> float:
    """Positional noise (standard deviation per component) of a set of centrelines.

    Local polynomials of degree ``degree`` in the chord-length parameter are
    fitted to every window of ``window`` consecutive points; the residuals of a
    smooth curve are O(h**(degree+1)) while white noise leaves residual variance
    ``sigma**2`` per degree of freedom. The median over windows (corrected for
    the chi-squared median) and then over frames makes the estimate insensitive
    to a few kinks.

    Parameters
    ----------
    position : ndarray, shape (T, P, D)
    window : int
        Number of points per local fit (> degree + 1).
    degree : int
        Degree of the local polynomials.
    max_frames : int
        At most this many frames (evenly chosen) are used.

    Returns
    -------
    float
        Estimated noise standard deviation, in length units (0 when P < window).
    """
    x = np.asarray(position, dtype=float)
    if x.shape[0] > max_frames:  # a subset of frames is plenty for one number
        x = x[np.linspace(0, x.shape[0] - 1, max_frames).round().astype(int)]
    t, p, d = x.shape
    if p < window:
        return 0.0
    u = arclength(x)
    idx = np.arange(window)[None, :] + np.arange(p - window + 1)[:, None]  # (W, w)
    uw = u[:, idx]  # (T, W, w)
    hw = np.maximum(uw[..., -1:] - uw[..., :1], 1e-300)
    z = (uw - uw.mean(axis=-1, keepdims=True)) / hw
    v = np.stack([z**j for j in range(degree + 1)], axis=-1)  # (T, W, w, degree+1)
    hat = v @ np.linalg.pinv(v)  # (T, W, w, w)
    xw = x[:, idx, :]  # (T, W, w, D)
    res = xw - hat @ xw
    dof = (window - degree - 1) * d  # residuals summed over components: rotation invariant
    var = np.sum(res**2, axis=(-2, -1)) / dof  # (T, W)
    median_chi2 = float(chi2.median(dof))
    per_frame = np.median(var, axis=1) * dof / median_chi2
    return float(np.sqrt(max(np.median(per_frame), 0.0)))


@dataclass
class Centreline:
    """Centrelines fitted by splines and sampled evenly in arclength.

    Attributes
    ----------
    s : ndarray, shape (N,)
        Arclength of the samples from the head, in length units.
    r : ndarray, shape (T, N, D)
        Fitted positions.
    dr, ddr, dddr : ndarray, shape (T, N, D)
        First three derivatives with respect to the spline parameter (chord
        length, possibly normalised); all geometric invariants computed from them
        are independent of the parametrisation.
    length : ndarray, shape (T,)
        Arclength of each fitted frame.
    noise : float
        Estimated (or given) positional noise.
    truncated : bool
        True when every frame was sampled on ``[0, min(length)]`` (material points
        at equal s), False when each frame was sampled on its own ``[0, length]``.
    smoothed : bool
        True when the data were smoothed (noisy data), False when interpolated.
    lam : float or None
        Penalty weight of the smoothing (relative units), None when interpolated.
    """

    s: np.ndarray
    r: np.ndarray
    dr: np.ndarray
    ddr: np.ndarray
    dddr: np.ndarray
    length: np.ndarray
    noise: float
    truncated: bool
    smoothed: bool = False
    lam: float | None = None

    @property
    def ndim(self) -> int:
        """Spatial dimension D."""
        return int(self.r.shape[-1])

    def take(self, frames: slice | np.ndarray) -> Centreline:
        """The centrelines of a subset of frames."""
        return Centreline(
            self.s,
            self.r[frames],
            self.dr[frames],
            self.ddr[frames],
            self.dddr[frames],
            self.length[frames],
            self.noise,
            self.truncated,
            self.smoothed,
            self.lam,
        )


def _pspline(
    x: np.ndarray,
    z: np.ndarray,
    degree: int,
    n_int: int,
    order: int,
    smoothing: float,
    gcv_frames: int = 64,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Penalised regression splines (Eilers & Marx) of all frames, lambda by pooled GCV.

    Returns the knot vector, the coefficients (T, nb, D) and the chosen lambda.
    """
    t_count, p, _ = x.shape
    knots = np.concatenate([np.zeros(degree), np.linspace(0.0, 1.0, n_int + 1), np.ones(degree)])
    nb = knots.size - degree - 1
    basis = np.stack(
        [
            BSpline.design_matrix(np.clip(z[i], 0.0, 1.0), knots, degree).toarray()
            for i in range(t_count)
        ]
    )
    diff = np.diff(np.eye(nb), order, axis=0)
    penalty = diff.T @ diff
    btb = np.einsum("tpi,tpj->tij", basis, basis)
    bty = np.einsum("tpi,tpd->tid", basis, x)
    scale = np.trace(btb.mean(axis=0)) / np.trace(penalty)
    sub = np.unique(np.linspace(0, t_count - 1, min(t_count, gcv_frames)).round().astype(int))
    best = (np.inf, 1.0)
    for lam in np.logspace(-10, 3, 40):
        a = btb[sub] + lam * scale * penalty
        c = np.linalg.solve(a, bty[sub])
        res = x[sub] - np.einsum("tpi,tid->tpd", basis[sub], c)
        trace = np.trace(np.linalg.solve(a, btb[sub]), axis1=1, axis2=2)
        dof_left = np.sum(p - trace)
        if dof_left <= 0:
            continue
        gcv = np.sum(res**2) / dof_left**2
        if gcv < best[0]:
            best = (gcv, lam)
    lam = best[1] * smoothing
    coef = np.linalg.solve(btb + lam * scale * penalty, bty)
    return knots, coef, float(lam)


def fit_centreline(
    position: np.ndarray,
    n_points: int | None = None,
    noise: float | None = None,
    smoothing: float = 1.0,
    truncate: bool = True,
) -> Centreline:
    """Fit each frame by a quintic spline and resample it evenly in arclength.

    Exact data (estimated noise below 1e-3 of the point spacing, e.g. simulation
    output) are interpolated by quintic splines in the chord-length parameter.
    Noisy data are fitted by quintic penalised regression splines (P-splines:
    B-splines on uniform knots, one knot interval per two points, with a
    third-order difference penalty), the penalty weight chosen by generalised
    cross-validation pooled over frames; the curvature of such a fit is
    unreliable within about a tenth of the length of either end, which the
    analysis therefore leaves out of the fields it decomposes.

    Parameters
    ----------
    position : ndarray, shape (T, P, D)
        Raw centreline points, head first, possibly noisy and unevenly spaced.
    n_points : int, optional
        Number N of output samples per frame (default: max(P, 20)).
    noise : float, optional
        Positional noise standard deviation; estimated by :func:`estimate_noise`
        when not given. Use 0 to force interpolation.
    smoothing : float
        Multiplier of the cross-validated penalty weight (noisy data only).
    truncate : bool
        Sample all frames on ``[0, min_t length]`` (thesis ch. 6: "truncated at
        the minimum extracted arclength"), so that a given ``s`` is the same
        material point in every frame of an inextensible filament; otherwise each
        frame is sampled on its own length.

    Returns
    -------
    Centreline
    """
    x = np.asarray(position, dtype=float)
    t_count, p, d = x.shape
    n = max(p, 20) if n_points is None else int(n_points)
    sigma = estimate_noise(x) if noise is None else float(noise)
    k = min(5, p - 1)
    chord = arclength(x)
    if np.any(chord[:, -1] <= 0):
        raise ValueError("a frame has zero length (all its points coincide).")
    spacing = float(np.median(np.diff(chord, axis=1)))
    # noise below 1e-3 of the point spacing (round-off, or the O(h^6) residual of exact
    # data) changes curvatures by well under 1 %: interpolate
    smoothed = sigma > 1e-3 * spacing and p >= 12
    lam = None
    if smoothed:
        z = chord / chord[:, -1:]
        knots, coef, lam = _pspline(x, z, k, max(6, (p - 1) // 2), 3, smoothing)
        splines = [BSpline(knots, coef[i], k) for i in range(t_count)]
        params = [(0.0, 1.0)] * t_count
    else:
        splines, params = [], []
        for i in range(t_count):
            u = chord[i]
            keep = np.concatenate([[True], np.diff(u) > 1e-12 * u[-1]])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                spl, _ = make_splprep(list(x[i, keep].T), u=u[keep], k=k, s=0)
            splines.append(spl)
            params.append((u[keep][0], u[keep][-1]))

    def ev(spl, u: np.ndarray, order: int) -> np.ndarray:
        val = np.asarray(spl(u, order))
        return val if smoothed else val.reshape(d, -1).T

    dense = max(8 * p, 400)
    lengths = np.empty(t_count)
    inverse = []
    for i, spl in enumerate(splines):
        ud = np.linspace(params[i][0], params[i][1], dense)
        speed = np.linalg.norm(ev(spl, ud, 1), axis=1)
        sd = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(ud))])
        inverse.append((sd, ud))
        lengths[i] = sd[-1]
    s_common = np.linspace(0.0, lengths.min() if truncate else lengths.mean(), n)
    out = np.empty((4, t_count, n, d))
    for i, spl in enumerate(splines):
        sd, ud = inverse[i]
        target = s_common if truncate else np.linspace(0.0, lengths[i], n)
        uj = np.interp(target, sd, ud)
        for order in range(4):
            out[order, i] = ev(spl, uj, order)
    return Centreline(
        s_common, out[0], out[1], out[2], out[3], lengths, sigma, truncate, smoothed, lam
    )


def interior_mask(s: np.ndarray, fraction: float = 0.1) -> np.ndarray:
    """Boolean mask of the samples farther than ``fraction`` of the length from both ends.

    Parameters
    ----------
    s : ndarray, shape (N,)
    fraction : float

    Returns
    -------
    ndarray of bool, shape (N,)
    """
    s = np.asarray(s, dtype=float)
    length = s[-1] - s[0]
    return (s >= s[0] + fraction * length - 1e-12) & (s <= s[-1] - fraction * length + 1e-12)


# ----------------------------------------------------------------------------- curvature


def _cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def signed_curvature_2d(cl: Centreline) -> np.ndarray:
    """Signed curvature of planar (2D) centrelines.

    Parameters
    ----------
    cl : Centreline
        With D = 2.

    Returns
    -------
    ndarray, shape (T, N)
        ``(x'y'' - y'x'') / |r'|**3``, positive when the curve turns counter-clockwise.
    """
    if cl.ndim != 2:
        raise ValueError("signed_curvature_2d needs two-dimensional centrelines.")
    speed = np.linalg.norm(cl.dr, axis=-1)
    return _cross2(cl.dr, cl.ddr) / speed**3


def frenet(cl: Centreline, torsion_eps: float = 0.05) -> tuple[np.ndarray, np.ndarray | None]:
    """Frenet curvature and (regularised) torsion of the centrelines.

    Parameters
    ----------
    cl : Centreline
    torsion_eps : float
        Regularisation ``eps = torsion_eps * median(kappa)`` (see module docstring).

    Returns
    -------
    kappa : ndarray, shape (T, N)
        Curvature ``|r' x r''| / |r'|**3`` (>= 0), inverse length units.
    tau : ndarray, shape (T, N) or None
        Regularised torsion, inverse length units; None for 2D data, where torsion
        does not apply.
    """
    speed = np.linalg.norm(cl.dr, axis=-1)
    if cl.ndim == 2:
        return np.abs(_cross2(cl.dr, cl.ddr)) / speed**3, None
    cr = np.cross(cl.dr, cl.ddr)
    cr2 = np.sum(cr**2, axis=-1)
    kappa = np.sqrt(cr2) / speed**3
    inner = interior_mask(cl.s)
    kscale = float(np.median(kappa[:, inner])) if np.any(inner) else float(np.median(kappa))
    eps = torsion_eps * kscale
    denom = cr2 + (eps * speed**3) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        tau = np.where(denom > 0, np.sum(cr * cl.dddr, axis=-1) / denom, 0.0)
    return kappa, tau


@dataclass
class BeatPlane:
    """Best-fit plane of every frame, oriented continuously in time.

    Attributes
    ----------
    centroid : ndarray, shape (T, 3)
    axes : ndarray, shape (T, 3, 3)
        Rows e1 (long axis, head to tail), e2 = n x e1, n (the plane normal);
        a right-handed orthonormal basis per frame.
    sigma : ndarray, shape (T, 3)
        RMS extent of the centred points along e1, e2 and n (the singular values
        over sqrt(N)); ``sigma[:, 2]`` is the RMS distance from the plane.
    degenerate : ndarray of bool, shape (T,)
        Frames whose plane is ill-defined (``sigma3 > 0.8 sigma2``, e.g. a circular
        helix); the followed normal there is mostly set by continuity.
    """

    centroid: np.ndarray
    axes: np.ndarray
    sigma: np.ndarray
    degenerate: np.ndarray

    @property
    def normal(self) -> np.ndarray:
        """Plane normals n, shape (T, 3)."""
        return self.axes[:, 2]

    @property
    def flatness(self) -> np.ndarray:
        """Out-of-plane extent ``sigma3 / sigma2`` of each frame, shape (T,)."""
        return self.sigma[:, 2] / np.maximum(self.sigma[:, 1], 1e-300)


def principal_extents(points: np.ndarray) -> np.ndarray:
    """RMS extents of each frame's centred points along its principal directions.

    Parameters
    ----------
    points : array_like, shape (T, N, D)
        Centrelines (D = 2 or 3), in length units.

    Returns
    -------
    ndarray, shape (T, D)
        ``sigma_1 >= ... >= sigma_D`` per frame (length units): the singular values of
        the centred points over ``sqrt(N)``. For 3D data ``sigma_3`` is the out-of-plane
        extent about the best-fit plane, ``sigma_3 / sigma_2`` its flatness.
    """
    x = np.asarray(points, dtype=float)
    xc = x - x.mean(axis=-2, keepdims=True)
    return np.linalg.svd(xc, compute_uv=False) / np.sqrt(x.shape[-2])


def beat_plane(
    points: np.ndarray, degenerate_ratio: float = 0.8, inertia: float = 0.25
) -> BeatPlane:
    """Per-frame best-fit (beat) plane of 3D centrelines, followed continuously in time.

    The plane of each frame is spanned by the two leading principal directions of
    its centred points (the plane a microscope focused on the beat would film).
    It is followed continuously: ``e1`` points from head to tail in the first
    frame, and in every later frame the normal ``n`` minimises
    ``n.C.n - mu (n.n_prev)**2`` (C the covariance of the frame's points,
    ``mu = inertia * sigma2**2``), i.e. it is the best-fit normal when the plane
    is well defined and stays close to the previous normal when it is not (two
    nearly equal small principal extents, e.g. a helix), instead of jumping
    between them; ``e1`` likewise. For a plane turning by theta per frame the
    normal lags by about ``inertia/(1+inertia) * theta`` (constant for a steady
    roll, so rates are unaffected). Sampling must resolve the roll (well under
    90 degrees per frame).

    Parameters
    ----------
    points : ndarray, shape (T, N, 3)
        Centrelines, ideally evenly spaced in arclength (``Centreline.r``).
    degenerate_ratio : float
        ``sigma3/sigma2`` above which the plane is flagged as ill-defined.
    inertia : float
        Weight of continuity relative to the in-plane extent (0: pure best fit).

    Returns
    -------
    BeatPlane
    """
    x = np.asarray(points, dtype=float)
    if x.shape[-1] != 3:
        raise ValueError("beat_plane needs three-dimensional centrelines.")
    t_count, n = x.shape[:2]
    centroid = x.mean(axis=1)
    xc = x - centroid[:, None, :]
    _, sv, vt = np.linalg.svd(xc, full_matrices=False)
    sigma = sv / np.sqrt(n)  # principal_extents, from the same decomposition
    cov = np.einsum("tni,tnj->tij", xc, xc) / n
    degenerate = sigma[:, 2] > degenerate_ratio * np.maximum(sigma[:, 1], 1e-300)
    e1, nrm = vt[0, 0].copy(), vt[0, 2].copy()
    if np.dot(x[0, -1] - x[0, 0], e1) < 0:
        e1 = -e1
    if nrm[np.argmax(np.abs(nrm))] < 0:
        nrm = -nrm
    axes = _follow_plane(np.ascontiguousarray(cov), np.ascontiguousarray(sigma[:, 1]),
                         e1, nrm, float(inertia))
    return BeatPlane(centroid, axes, sigma, degenerate)


@numba.njit(cache=True)
def _follow_plane(cov: np.ndarray, sigma2: np.ndarray, e1: np.ndarray, nrm: np.ndarray,
                  inertia: float) -> np.ndarray:  # pragma: no cover - compiled
    """The axes ``(e1, e2, n)`` of every frame's plane, followed from the first frame's
    ``e1`` and ``nrm`` (:func:`beat_plane`); shape (T, 3, 3)."""
    t_count = cov.shape[0]
    axes = np.empty((t_count, 3, 3))
    e1_prev, n_prev = e1.copy(), nrm.copy()
    for i in range(t_count):
        if i == 0:
            e1, nrm = e1_prev.copy(), n_prev.copy()
        else:
            mu = inertia * sigma2[i] ** 2
            _, vec = np.linalg.eigh(cov[i] - mu * np.outer(n_prev, n_prev))
            nrm = vec[:, 0].copy()
            if np.dot(nrm, n_prev) < 0:
                nrm = -nrm
            proj = np.eye(3) - np.outer(nrm, nrm)
            m1 = proj @ (cov[i] + mu * np.outer(e1_prev, e1_prev)) @ proj
            _, vec = np.linalg.eigh(m1)
            e1 = vec[:, 2].copy()
            if np.dot(e1, e1_prev) < 0:
                e1 = -e1
        e1 = e1 - np.dot(e1, nrm) * nrm
        e1 = e1 / np.sqrt(np.dot(e1, e1))
        e2 = np.array([nrm[1] * e1[2] - nrm[2] * e1[1], nrm[2] * e1[0] - nrm[0] * e1[2],
                       nrm[0] * e1[1] - nrm[1] * e1[0]])
        axes[i, 0] = e1
        axes[i, 1] = e2
        axes[i, 2] = nrm
        e1_prev, n_prev = e1, nrm
    return axes


def projected_curvature(cl: Centreline, normal: np.ndarray) -> np.ndarray:
    """Signed curvature of the centrelines projected on planes of given normals.

    Parameters
    ----------
    cl : Centreline
        Three-dimensional.
    normal : ndarray, shape (T, 3)
        Unit normal of the projection plane of each frame (``BeatPlane.normal``);
        its orientation sets the sign (counter-clockwise about ``n`` is positive).

    Returns
    -------
    ndarray, shape (T, N)
        ``((r' x r'') . n) / |p'|**3`` with ``p' = r' - (r'.n) n``: the curvature
        of the projected curve at the material points ``s``.
    """
    nrm = np.asarray(normal, dtype=float)[:, None, :]
    num = np.sum(np.cross(cl.dr, cl.ddr) * nrm, axis=-1)
    p1 = cl.dr - np.sum(cl.dr * nrm, axis=-1, keepdims=True) * nrm
    sp = np.maximum(np.linalg.norm(p1, axis=-1), 1e-12 * np.linalg.norm(cl.dr, axis=-1).max())
    return num / sp**3


def tangent_angle(cl: Centreline, plane: BeatPlane | None = None) -> np.ndarray:
    """Tangent angle of planar (or beat-plane-projected) centrelines.

    The angle of the (projected) tangent, unwrapped along s, minus its mean along
    the filament in each frame, so that rigid rotations within the plane drop out.

    Parameters
    ----------
    cl : Centreline
    plane : BeatPlane, optional
        Required for 3D data: the tangent is projected on (e1, e2) of each frame.

    Returns
    -------
    ndarray, shape (T, N)
        Tangent angle in radians.
    """
    if cl.ndim == 2:
        a, b = cl.dr[..., 0], cl.dr[..., 1]
    else:
        if plane is None:
            raise ValueError("tangent_angle needs the beat plane for 3D data.")
        a = np.einsum("tnd,td->tn", cl.dr, plane.axes[:, 0])
        b = np.einsum("tnd,td->tn", cl.dr, plane.axes[:, 1])
    psi = np.unwrap(np.arctan2(b, a), axis=1)
    return psi - psi.mean(axis=1, keepdims=True)
