"""The batch kernel in numpy: members on the leading axis, the time loop in Python.

It performs, member by member, exactly the operations of
:func:`ringnav.batch.scalar.run_member` in the same order, so both kernels (and
the single-run engine) agree to rounding. Members of different kinds (VdP or
circle, sign mode, disturbance) are evaluated side by side and selected with
``numpy.where``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ringnav.batch import layout as L
from ringnav.batch.pack import BatchInputs
from ringnav.metrics import RING_TOLERANCE, TRANSIENT_WINDOW
from ringnav.references.base import FloatArray

PI = math.pi
TWO_PI = 2.0 * math.pi


def _wrap(a: FloatArray) -> FloatArray:
    return np.asarray(PI - np.mod(PI - a, TWO_PI))


def _neumaier(
    total: FloatArray, comp: FloatArray, x: FloatArray, on: NDArray[np.bool_]
) -> tuple[FloatArray, FloatArray]:
    tmp = total + x
    step = np.where(np.abs(total) >= x, (total - tmp) + x, (x - tmp) + total)
    return np.where(on, tmp, total), np.where(on, comp + step, comp)


def run_numpy(inputs: BatchInputs, *, radius: float | None = None) -> tuple[FloatArray, FloatArray]:
    """Simulate every valid member; return the metrics ``(N, N_METRICS)`` and final states.

    Refused members (``inputs.valid`` false) get NaN metrics and zero final states.
    """
    with np.errstate(all="ignore"):
        return _run(inputs, radius if radius is not None else inputs.config.divergence_radius)


def _run(inputs: BatchInputs, radius: float) -> tuple[FloatArray, FloatArray]:
    cfg = inputs.config
    n, dt, sub = cfg.n_steps, cfg.dt, cfg.substeps
    P = inputs.params
    N = P.shape[0]
    vdp = P[:, L.REF_KIND] == L.REF_VDP
    mu, eps, rho = P[:, L.MU], P[:, L.EPS], P[:, L.RHO]
    cx, cy, sgn = P[:, L.CX], P[:, L.CY], P[:, L.DSIGN]
    k1, k2, k3, ks, phi = P[:, L.K1], P[:, L.K2], P[:, L.K3], P[:, L.KS], P[:, L.PHI]
    mode = P[:, L.SIGN_MODE]
    dkind = P[:, L.DIST_KIND]
    a1, a2, w1, w2 = P[:, L.A1], P[:, L.A2], P[:, L.W1], P[:, L.W2]
    p1, p2 = P[:, L.P1], P[:, L.P2]
    is_sin = dkind == L.DIST_SINUSOID
    is_rand = dkind == L.DIST_RANDOM
    hold = np.where(is_rand, P[:, L.HOLD], 1.0)
    tstart, tlast = inputs.table_start, inputs.table_len - 1
    table = inputs.table

    rho2 = rho**2
    smu = sgn * mu
    nsmu = -sgn * mu
    eps2 = eps**2
    mu2 = mu**2
    csgn = -sgn
    c_off = csgn * PI / 2.0
    c_vr = rho * mu * 1.0
    c_wr = csgn * mu * 1.0
    c_rate = -sgn * mu
    h = dt / sub
    half_h = 0.5 * h
    sixth_h = h / 6.0
    tol = RING_TOLERANCE * rho

    x, y, th = (inputs.q0[:, i].copy() for i in range(3))
    sa, sb = inputs.s0[:, 0].copy(), inputs.s0[:, 1].copy()
    alive = inputs.valid.copy()
    ninf = np.full(N, -np.inf)
    pk = {m: ninf.copy() for m in ("v", "w", "e1", "e2", "e3", "pos", "ult_e1", "ult_s3")}
    half = n // 2
    iae_pos, c_pos, iae_e3, c_e3 = (np.zeros(N) for _ in range(4))
    last_out = np.full(N, -1, dtype=np.int64)
    n_samples = n + 1
    tail = n_samples - max(2, n_samples // 10)
    ang_first, ang_prev, corr = np.zeros(N), np.zeros(N), np.zeros(N)
    died_at = np.full(N, np.nan)
    final = {m: np.full(N, np.nan) for m in ("e1", "e2", "e3", "rerr")}

    def field(za: FloatArray, zb: FloatArray) -> tuple[FloatArray, FloatArray]:
        rx = za - cx
        ry = zb - cy
        delta = rx * rx + ry * ry - rho2
        return smu * ry, nsmu * rx - eps * delta * ry

    def disturbance(ts: float) -> tuple[FloatArray, FloatArray]:
        idx = np.clip(np.floor(ts / hold).astype(np.int64), 0, tlast) + tstart
        d1 = np.where(is_sin, a1 * np.sin(w1 * ts + p1), np.where(is_rand, table[idx, 0], 0.0))
        d2 = np.where(is_sin, a2 * np.sin(w2 * ts + p2), np.where(is_rand, table[idx, 1], 0.0))
        return d1, d2

    for k in range(n + 1):
        t = k * dt
        rx = sa - cx
        ry = sb - cy
        r2 = rx * rx + ry * ry
        delta = r2 - rho2
        fx = smu * ry
        fy = nsmu * rx - eps * delta * ry
        num = mu * (2.0 * eps2 * delta * ry**4 - sgn * mu * eps * rx * ry * delta - mu2 * r2)
        den = mu2 * r2 + 2.0 * sgn * mu * eps * rx * ry * delta + eps2 * delta**2 * ry**2
        xr = np.where(vdp, sa, cx + rho * np.cos(sa))
        yr = np.where(vdp, sb, cy + rho * np.sin(sa))
        thr = np.where(vdp, np.arctan2(fy, fx), _wrap(sa + c_off))
        vr = np.where(vdp, np.hypot(fx, fy), c_vr)
        wr = np.where(vdp, sgn * num / den, c_wr)
        ddx = xr - x
        ddy = yr - y
        c = np.cos(th)
        s = np.sin(th)
        e1 = c * ddx + s * ddy
        e2 = -s * ddx + c * ddy
        e3 = _wrap(thr - th)
        s3 = np.sin(e3)
        om = wr + k2 * vr * e2 + k3 * s3
        pred = e1 + dt * e2 * om
        sg_imp = np.clip(pred / (dt * ks), -1.0, 1.0)
        sg = np.where(
            mode == L.SIGN_EXPLICIT,
            np.sign(e1),
            np.where(mode == L.SIGN_SATURATION, np.clip(e1 / phi, -1.0, 1.0), sg_imp),
        )
        e1u = np.where(mode == L.SIGN_IMPLICIT, (pred - dt * ks * sg_imp) / (1.0 + dt * k1), e1)
        v = k1 * e1u + ks * sg + vr * np.cos(e3)

        ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(th) & np.isfinite(v)
        ok &= np.isfinite(om) & np.isfinite(xr) & np.isfinite(yr)
        ok &= (np.hypot(x, y) < radius) & (np.hypot(xr, yr) < radius)
        bad = alive & ~ok
        if np.any(bad):
            died_at[bad] = t
            last_out[bad] = n
            alive &= ~bad
        if not np.any(alive):
            break
        ae1, ae2, ae3 = np.abs(e1), np.abs(e2), np.abs(e3)
        pos = ae1 + ae2
        for name, val in (
            ("v", np.abs(v)),
            ("w", np.abs(om)),
            ("e1", ae1),
            ("e2", ae2),
            ("e3", ae3),
            ("pos", pos),
        ):
            pk[name] = np.where(alive, np.maximum(pk[name], val), pk[name])
        if k >= half:
            for name, val in (("ult_e1", ae1), ("ult_s3", np.abs(s3))):
                pk[name] = np.where(alive, np.maximum(pk[name], val), pk[name])
        if t < TRANSIENT_WINDOW:
            iae_pos, c_pos = _neumaier(iae_pos, c_pos, pos, alive)
            iae_e3, c_e3 = _neumaier(iae_e3, c_e3, ae3, alive)
        rerr = np.abs(np.hypot(x - cx, y - cy) - rho)
        last_out = np.where(alive & ~(rerr < tol), k, last_out)
        if k >= tail:
            ang = np.arctan2(y - cy, x - cx)
            if k == tail:
                ang_first = np.where(alive, ang, ang_first)
            else:
                dd = ang - ang_prev
                ddmod = np.mod(dd + PI, TWO_PI) - PI
                ddmod = np.where((ddmod == -PI) & (dd > 0.0), PI, ddmod)
                corr = np.where(alive & (np.abs(dd) >= PI), corr + (ddmod - dd), corr)
            ang_prev = np.where(alive, ang, ang_prev)
        if k == n:
            for name, val in (("e1", ae1), ("e2", ae2), ("e3", ae3), ("rerr", rerr)):
                final[name] = np.where(alive, val, np.nan)
            break
        for j in range(sub):
            tau = t + j * h
            d1, d2 = disturbance(tau)
            speed = v + d1
            ax, ay, at = speed * np.cos(th), speed * np.sin(th), om + d2
            aa, ab = field(sa, sb)
            aa = np.where(vdp, aa, c_rate)
            ab = np.where(vdp, ab, 0.0)
            zs = (x + half_h * ax, y + half_h * ay, th + half_h * at)
            za, zb = sa + half_h * aa, sb + half_h * ab
            ks_ = []
            for stage in (1, 2, 3):
                ts = tau + h if stage == 3 else tau + 0.5 * h
                d1, d2 = disturbance(ts)
                speed = v + d1
                kx, ky, kt = speed * np.cos(zs[2]), speed * np.sin(zs[2]), om + d2
                ka, kb = field(za, zb)
                ka = np.where(vdp, ka, c_rate)
                kb = np.where(vdp, kb, 0.0)
                ks_.append((kx, ky, kt, ka, kb))
                step = half_h if stage == 1 else h
                zs = (x + step * kx, y + step * ky, th + step * kt)
                za, zb = sa + step * ka, sb + step * kb
            (bx, by, bt, ba, bb), (cx_, cy_, ct, ca, cb), (dx_, dy_, dt_, da, db) = ks_
            # Stopped members keep the state they were stopped in.
            x = np.where(alive, x + sixth_h * (ax + 2.0 * (bx + cx_) + dx_), x)
            y = np.where(alive, y + sixth_h * (ay + 2.0 * (by + cy_) + dy_), y)
            th = np.where(alive, th + sixth_h * (at + 2.0 * (bt + ct) + dt_), th)
            sa = np.where(alive, sa + sixth_h * (aa + 2.0 * (ba + ca) + da), sa)
            sb = np.where(alive, sb + sixth_h * (ab + 2.0 * (bb + cb) + db), sb)
        th = np.where(alive, _wrap(th), th)
        sa = np.where(alive & ~vdp, _wrap(sa), sa)

    M = np.full((N, L.N_METRICS), np.nan)
    for name, col in (
        ("v", L.M_PEAK_V),
        ("w", L.M_PEAK_OMEGA),
        ("e1", L.M_PEAK_E1),
        ("e2", L.M_PEAK_E2),
        ("e3", L.M_PEAK_E3),
        ("pos", L.M_PEAK_POS),
    ):
        M[:, col] = np.where(pk[name] > -np.inf, pk[name], np.nan)
    dead = ~np.isnan(died_at)
    for name, col in (("ult_e1", L.M_ULT_E1), ("ult_s3", L.M_ULT_S3)):
        M[:, col] = np.where(dead | (pk[name] == -np.inf), np.nan, pk[name])
    early = died_at < TRANSIENT_WINDOW
    M[:, L.M_IAE_POS] = np.where(early, np.nan, (iae_pos + c_pos) * dt)
    M[:, L.M_IAE_E3] = np.where(early, np.nan, (iae_e3 + c_e3) * dt)
    M[:, L.M_FINAL_E1] = final["e1"]
    M[:, L.M_FINAL_E2] = final["e2"]
    M[:, L.M_FINAL_E3] = final["e3"]
    M[:, L.M_FINAL_RERR] = final["rerr"]
    M[:, L.M_TIME_TO_RING] = np.where(
        last_out < 0, 0.0, np.where(last_out + 1 <= n, (last_out + 1) * dt, np.nan)
    )
    swept = (ang_prev + corr) - ang_first
    circ = np.where(np.isfinite(swept) & (swept != 0.0), np.where(swept > 0.0, 1.0, -1.0), 0.0)
    M[:, L.M_CIRCULATION] = np.where(np.isnan(died_at), circ, 0.0)
    M[:, L.M_DIVERGED_AT] = died_at
    F = np.stack((x, y, th, sa, np.where(vdp, sb, 0.0)), axis=-1)
    invalid = ~inputs.valid
    M[invalid] = np.nan
    F[invalid] = 0.0
    return M, F
