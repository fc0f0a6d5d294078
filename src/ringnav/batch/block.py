"""Blocks of members in lock-step: the vectorized source of the compiled kernel.

:func:`run_block` advances ``LANES`` members of the same kinds (reference,
sign mode, disturbance) together, sample by sample. Every per-member quantity
lives in a row of one ``(rows, LANES)`` work array and every step is a short
loop over the lanes with no branches and no library calls, so that LLVM (via
numba) turns it into SIMD instructions: the members of a block fill the vector
lanes and hide each other's latencies, where a lone member's time loop is one
long dependency chain. The operations and their order are those of
:func:`ringnav.batch.scalar.run_member` (same formulas; ``hypot`` is
``sqrt(x*x + y*y)`` here), so results agree with it and with the numpy kernel
to rounding. Plain Python; :mod:`ringnav.batch.kernel_numba` compiles it with
the elementary functions of :mod:`ringnav.batch.scalar` inlined.
"""

from __future__ import annotations

import math

import numpy as np

from ringnav.batch import layout as L
from ringnav.batch.scalar import NAN, PI, TWO_PI, fast_atan2, fast_sincos, fast_wrap
from ringnav.metrics import RING_TOLERANCE, TRANSIENT_WINDOW

#: Members per block (vector lanes; 8 doubles fill an AVX-512 register).
LANES = 8

# Rows of the work array. Parameters first, then state, then metrics.
(
    MU, EPS, RHO, CX, CY, SGN, K1, K2, K3, KS, PHI, A1, A2, W1, W2, P1, P2, HOLD, TS, TL,
    RHO2, SMU, NSMU, EPS2, MU2, COFF, CVR, CWR, CRATE, TOL,
    X, Y, TH, SA, SB, V, OM, XR, YR, ALIVE,
    D1A, D2A, D1B, D2B, D1C, D2C,
    PK_V, PK_W, PK_E1, PK_E2, PK_E3, PK_POS, ULT_E1, ULT_S3,
    IAE_POS, C_POS, IAE_E3, C_E3, AE1, AE2, AE3, AS3, RERR,
    LAST_OUT, ANG_FIRST, ANG_PREV, CORR, DIED,
    FE1, FE2, FE3, FRERR,
    ROWS,
) = range(73)  # fmt: skip


def run_block(P, Q0, S0, table, idx, nb, tstart, tlen, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Simulate members ``idx[:nb]`` (``idx`` has ``LANES`` entries; extra lanes repeat one).

    All members of a block share ``REF_KIND``, ``SIGN_MODE`` and ``DIST_KIND``.
    """
    Z = np.empty((ROWS, LANES))
    first = idx[0]
    vdp = P[first, L.REF_KIND] == L.REF_VDP
    mode = P[first, L.SIGN_MODE]
    dkind = P[first, L.DIST_KIND]
    h = dt / sub
    half_h = 0.5 * h
    sixth_h = h / 6.0
    n_samples = n + 1
    tail = n_samples - max(2, n_samples // 10)
    half = n // 2
    for i in range(LANES):
        m = idx[i]
        for r, c in (
            (MU, L.MU), (EPS, L.EPS), (RHO, L.RHO), (CX, L.CX), (CY, L.CY), (SGN, L.DSIGN),
            (K1, L.K1), (K2, L.K2), (K3, L.K3), (KS, L.KS), (PHI, L.PHI), (A1, L.A1),
            (A2, L.A2), (W1, L.W1), (W2, L.W2), (P1, L.P1), (P2, L.P2), (HOLD, L.HOLD),
        ):  # fmt: skip
            Z[r, i] = P[m, c]
        Z[TS, i] = tstart[m]
        Z[TL, i] = tlen[m]
        Z[X, i] = Q0[m, 0]
        Z[Y, i] = Q0[m, 1]
        Z[TH, i] = Q0[m, 2]
        Z[SA, i] = S0[m, 0]
        Z[SB, i] = S0[m, 1]
    for i in range(LANES):
        sgn = Z[SGN, i]
        mu = Z[MU, i]
        Z[RHO2, i] = Z[RHO, i] ** 2
        Z[SMU, i] = sgn * mu
        Z[NSMU, i] = -sgn * mu
        Z[EPS2, i] = Z[EPS, i] ** 2
        Z[MU2, i] = mu**2
        Z[COFF, i] = -sgn * PI / 2.0
        Z[CVR, i] = Z[RHO, i] * mu * 1.0
        Z[CWR, i] = -sgn * mu * 1.0
        Z[CRATE, i] = -sgn * mu
        Z[TOL, i] = RING_TOLERANCE * Z[RHO, i]
        Z[ALIVE, i] = 1.0
        for r in (PK_V, PK_W, PK_E1, PK_E2, PK_E3, PK_POS, ULT_E1, ULT_S3):
            Z[r, i] = -math.inf
        for r in (IAE_POS, C_POS, IAE_E3, C_E3, ANG_FIRST, ANG_PREV, CORR):
            Z[r, i] = 0.0
        Z[LAST_OUT, i] = -1.0
        for r in (DIED, FE1, FE2, FE3, FRERR):
            Z[r, i] = NAN

    for k in range(n + 1):
        t = k * dt
        for i in range(LANES):
            x = Z[X, i]
            y = Z[Y, i]
            th = Z[TH, i]
            sa = Z[SA, i]
            sb = Z[SB, i]
            cx = Z[CX, i]
            cy = Z[CY, i]
            if vdp:
                xr = sa
                yr = sb
                rx = sa - cx
                ry = sb - cy
                r2 = rx * rx + ry * ry
                delta = r2 - Z[RHO2, i]
                fx = Z[SMU, i] * ry
                fy = Z[NSMU, i] * rx - Z[EPS, i] * delta * ry
                thr = fast_atan2(fy, fx)
                vr = math.sqrt(fx * fx + fy * fy)
                mu = Z[MU, i]
                eps = Z[EPS, i]
                sgn = Z[SGN, i]
                # ry**4 as two squarings (numpy's pow may differ by an ulp); x**2 is x*x.
                ry2 = ry * ry
                num = mu * (
                    2.0 * Z[EPS2, i] * delta * (ry2 * ry2) - sgn * mu * eps * rx * ry * delta
                    - Z[MU2, i] * r2
                )  # fmt: skip
                den = (
                    Z[MU2, i] * r2 + 2.0 * sgn * mu * eps * rx * ry * delta
                    + Z[EPS2, i] * (delta * delta) * ry2
                )  # fmt: skip
                wr = sgn * num / den
            else:
                sn_a, cs_a = fast_sincos(sa)
                xr = cx + Z[RHO, i] * cs_a
                yr = cy + Z[RHO, i] * sn_a
                thr = fast_wrap(sa + Z[COFF, i])
                vr = Z[CVR, i]
                wr = Z[CWR, i]
            ddx = xr - x
            ddy = yr - y
            s, c = fast_sincos(th)
            e1 = c * ddx + s * ddy
            e2 = -s * ddx + c * ddy
            e3 = fast_wrap(thr - th)
            s3, c3 = fast_sincos(e3)
            om = wr + Z[K2, i] * vr * e2 + Z[K3, i] * s3
            k1 = Z[K1, i]
            ks = Z[KS, i]
            pred = e1 + dt * e2 * om
            sg_imp = min(max(pred / (dt * ks), -1.0), 1.0)
            sg_exp = 1.0 if e1 > 0.0 else (-1.0 if e1 < 0.0 else 0.0)
            sg_sat = min(max(e1 / Z[PHI, i], -1.0), 1.0)
            imp = mode == L.SIGN_IMPLICIT
            sg = sg_imp if imp else (sg_sat if mode == L.SIGN_SATURATION else sg_exp)
            e1u = (pred - dt * ks * sg_imp) / (1.0 + dt * k1) if imp else e1
            v = k1 * e1u + ks * sg + vr * c3
            Z[V, i] = v
            Z[OM, i] = om
            Z[XR, i] = xr
            Z[YR, i] = yr
            Z[AE1, i] = abs(e1)
            Z[AE2, i] = abs(e2)
            Z[AE3, i] = abs(e3)
            Z[AS3, i] = abs(s3)
        for i in range(LANES):
            x = Z[X, i]
            y = Z[Y, i]
            th = Z[TH, i]
            cx = Z[CX, i]
            cy = Z[CY, i]
            v = Z[V, i]
            om = Z[OM, i]
            xr = Z[XR, i]
            yr = Z[YR, i]
            inf = math.inf
            ok = (abs(x) < inf) & (abs(y) < inf) & (abs(th) < inf) & (abs(v) < inf)
            ok = ok & (abs(om) < inf) & (abs(xr) < inf) & (abs(yr) < inf)
            ok = ok & ((abs(x) + abs(y) < radius) | (math.sqrt(x * x + y * y) < radius))
            ok = ok & ((abs(xr) + abs(yr) < radius) | (math.sqrt(xr * xr + yr * yr) < radius))
            was = Z[ALIVE, i] > 0.5
            dies = was & (not ok)
            al = was & ok
            Z[DIED, i] = t if dies else Z[DIED, i]
            Z[LAST_OUT, i] = n if dies else Z[LAST_OUT, i]
            Z[ALIVE, i] = 1.0 if al else 0.0
            ae1 = Z[AE1, i]
            ae2 = Z[AE2, i]
            ae3 = Z[AE3, i]
            pos = ae1 + ae2
            Z[PK_V, i] = max(Z[PK_V, i], abs(v)) if al else Z[PK_V, i]
            Z[PK_W, i] = max(Z[PK_W, i], abs(om)) if al else Z[PK_W, i]
            Z[PK_E1, i] = max(Z[PK_E1, i], ae1) if al else Z[PK_E1, i]
            Z[PK_E2, i] = max(Z[PK_E2, i], ae2) if al else Z[PK_E2, i]
            Z[PK_E3, i] = max(Z[PK_E3, i], ae3) if al else Z[PK_E3, i]
            Z[PK_POS, i] = max(Z[PK_POS, i], pos) if al else Z[PK_POS, i]
            rerr = abs(math.sqrt((x - cx) * (x - cx) + (y - cy) * (y - cy)) - Z[RHO, i])
            Z[RERR, i] = rerr
            outside = al & (not (rerr < Z[TOL, i]))
            Z[LAST_OUT, i] = k if outside else Z[LAST_OUT, i]
        if k >= half:
            for i in range(LANES):
                al = Z[ALIVE, i] > 0.5
                Z[ULT_E1, i] = max(Z[ULT_E1, i], Z[AE1, i]) if al else Z[ULT_E1, i]
                Z[ULT_S3, i] = max(Z[ULT_S3, i], Z[AS3, i]) if al else Z[ULT_S3, i]
        if k == n:
            for i in range(LANES):
                al = Z[ALIVE, i] > 0.5
                Z[FE1, i] = Z[AE1, i] if al else NAN
                Z[FE2, i] = Z[AE2, i] if al else NAN
                Z[FE3, i] = Z[AE3, i] if al else NAN
                Z[FRERR, i] = Z[RERR, i] if al else NAN
        if t < TRANSIENT_WINDOW:
            for i in range(LANES):
                al = Z[ALIVE, i] > 0.5
                pos = Z[AE1, i] + Z[AE2, i]
                tot = Z[IAE_POS, i]
                tmp = tot + pos
                step = (tot - tmp) + pos if abs(tot) >= pos else (pos - tmp) + tot
                Z[C_POS, i] = Z[C_POS, i] + step if al else Z[C_POS, i]
                Z[IAE_POS, i] = tmp if al else tot
                ae3 = Z[AE3, i]
                tot = Z[IAE_E3, i]
                tmp = tot + ae3
                step = (tot - tmp) + ae3 if abs(tot) >= ae3 else (ae3 - tmp) + tot
                Z[C_E3, i] = Z[C_E3, i] + step if al else Z[C_E3, i]
                Z[IAE_E3, i] = tmp if al else tot
        if k >= tail:
            for i in range(LANES):
                al = Z[ALIVE, i] > 0.5
                ang = fast_atan2(Z[Y, i] - Z[CY, i], Z[X, i] - Z[CX, i])
                if k == tail:
                    Z[ANG_FIRST, i] = ang if al else Z[ANG_FIRST, i]
                else:
                    dd = ang - Z[ANG_PREV, i]
                    u = dd + PI
                    ddmod = (u - TWO_PI * math.floor(u / TWO_PI)) - PI
                    ddmod = PI if (ddmod == -PI) & (dd > 0.0) else ddmod
                    fix = al & (abs(dd) >= PI)
                    Z[CORR, i] = Z[CORR, i] + (ddmod - dd) if fix else Z[CORR, i]
                Z[ANG_PREV, i] = ang if al else Z[ANG_PREV, i]
        alive = 0
        for i in range(LANES):
            alive += Z[ALIVE, i] > 0.5
        if alive == 0 or k == n:
            break
        for j in range(sub):
            tau = t + j * h
            t_mid = tau + 0.5 * h
            t_end = tau + h
            # Disturbance at the three distinct stage times (stages 2 and 3 share one).
            if dkind == L.DIST_SINUSOID:
                for i in range(LANES):
                    a1 = Z[A1, i]
                    a2 = Z[A2, i]
                    w1 = Z[W1, i]
                    w2 = Z[W2, i]
                    p1 = Z[P1, i]
                    p2 = Z[P2, i]
                    Z[D1A, i] = a1 * fast_sincos(w1 * tau + p1)[0]
                    Z[D2A, i] = a2 * fast_sincos(w2 * tau + p2)[0]
                    Z[D1B, i] = a1 * fast_sincos(w1 * t_mid + p1)[0]
                    Z[D2B, i] = a2 * fast_sincos(w2 * t_mid + p2)[0]
                    Z[D1C, i] = a1 * fast_sincos(w1 * t_end + p1)[0]
                    Z[D2C, i] = a2 * fast_sincos(w2 * t_end + p2)[0]
            elif dkind == L.DIST_RANDOM:
                for i in range(LANES):
                    last = Z[TL, i] - 1.0
                    hold = Z[HOLD, i]
                    ra = int(min(max(math.floor(tau / hold), 0.0), last) + Z[TS, i])
                    rb = int(min(max(math.floor(t_mid / hold), 0.0), last) + Z[TS, i])
                    rc = int(min(max(math.floor(t_end / hold), 0.0), last) + Z[TS, i])
                    Z[D1A, i] = table[ra, 0]
                    Z[D2A, i] = table[ra, 1]
                    Z[D1B, i] = table[rb, 0]
                    Z[D2B, i] = table[rb, 1]
                    Z[D1C, i] = table[rc, 0]
                    Z[D2C, i] = table[rc, 1]
            else:
                for i in range(LANES):
                    for r in (D1A, D2A, D1B, D2B, D1C, D2C):
                        Z[r, i] = 0.0
            # The four RK4 stages of robot and reference, lane by lane, in registers.
            for i in range(LANES):
                x = Z[X, i]
                y = Z[Y, i]
                th = Z[TH, i]
                sa = Z[SA, i]
                sb = Z[SB, i]
                v = Z[V, i]
                om = Z[OM, i]
                cx = Z[CX, i]
                cy = Z[CY, i]
                rho2 = Z[RHO2, i]
                smu = Z[SMU, i]
                nsmu = Z[NSMU, i]
                eps = Z[EPS, i]
                crate = Z[CRATE, i]

                speed = v + Z[D1A, i]
                sz, cz = fast_sincos(th)
                k1x = speed * cz
                k1y = speed * sz
                k1t = om + Z[D2A, i]
                if vdp:
                    rx = sa - cx
                    ry = sb - cy
                    delta = rx * rx + ry * ry - rho2
                    k1a = smu * ry
                    k1b = nsmu * rx - eps * delta * ry
                else:
                    k1a = crate
                    k1b = 0.0

                zt = th + half_h * k1t
                za = sa + half_h * k1a
                zb = sb + half_h * k1b
                speed = v + Z[D1B, i]
                sz, cz = fast_sincos(zt)
                k2x = speed * cz
                k2y = speed * sz
                k2t = om + Z[D2B, i]
                if vdp:
                    rx = za - cx
                    ry = zb - cy
                    delta = rx * rx + ry * ry - rho2
                    k2a = smu * ry
                    k2b = nsmu * rx - eps * delta * ry
                else:
                    k2a = crate
                    k2b = 0.0

                zt = th + half_h * k2t
                za = sa + half_h * k2a
                zb = sb + half_h * k2b
                sz, cz = fast_sincos(zt)
                k3x = speed * cz
                k3y = speed * sz
                k3t = om + Z[D2B, i]
                if vdp:
                    rx = za - cx
                    ry = zb - cy
                    delta = rx * rx + ry * ry - rho2
                    k3a = smu * ry
                    k3b = nsmu * rx - eps * delta * ry
                else:
                    k3a = crate
                    k3b = 0.0

                zt = th + h * k3t
                za = sa + h * k3a
                zb = sb + h * k3b
                speed = v + Z[D1C, i]
                sz, cz = fast_sincos(zt)
                k4x = speed * cz
                k4y = speed * sz
                k4t = om + Z[D2C, i]
                if vdp:
                    rx = za - cx
                    ry = zb - cy
                    delta = rx * rx + ry * ry - rho2
                    k4a = smu * ry
                    k4b = nsmu * rx - eps * delta * ry
                else:
                    k4a = crate
                    k4b = 0.0

                al = Z[ALIVE, i] > 0.5
                nx = x + sixth_h * (k1x + 2.0 * (k2x + k3x) + k4x)
                ny = y + sixth_h * (k1y + 2.0 * (k2y + k3y) + k4y)
                nt = th + sixth_h * (k1t + 2.0 * (k2t + k3t) + k4t)
                na = sa + sixth_h * (k1a + 2.0 * (k2a + k3a) + k4a)
                nb_ = sb + sixth_h * (k1b + 2.0 * (k2b + k3b) + k4b)
                Z[X, i] = nx if al else x
                Z[Y, i] = ny if al else y
                Z[TH, i] = nt if al else th
                Z[SA, i] = na if al else sa
                Z[SB, i] = nb_ if al else sb
        for i in range(LANES):
            al = Z[ALIVE, i] > 0.5
            Z[TH, i] = fast_wrap(Z[TH, i]) if al else Z[TH, i]
            if not vdp:
                Z[SA, i] = fast_wrap(Z[SA, i]) if al else Z[SA, i]

    for i in range(nb):
        m = idx[i]
        out = M[m]
        for r, c in (
            (PK_V, L.M_PEAK_V), (PK_W, L.M_PEAK_OMEGA), (PK_E1, L.M_PEAK_E1),
            (PK_E2, L.M_PEAK_E2), (PK_E3, L.M_PEAK_E3), (PK_POS, L.M_PEAK_POS),
        ):  # fmt: skip
            out[c] = Z[r, i] if Z[r, i] > -math.inf else NAN
        died = Z[DIED, i]
        dead = not math.isnan(died)
        out[L.M_ULT_E1] = NAN if dead or Z[ULT_E1, i] == -math.inf else Z[ULT_E1, i]
        out[L.M_ULT_S3] = NAN if dead or Z[ULT_S3, i] == -math.inf else Z[ULT_S3, i]
        early = died < TRANSIENT_WINDOW
        out[L.M_IAE_POS] = NAN if early else (Z[IAE_POS, i] + Z[C_POS, i]) * dt
        out[L.M_IAE_E3] = NAN if early else (Z[IAE_E3, i] + Z[C_E3, i]) * dt
        out[L.M_FINAL_E1] = Z[FE1, i]
        out[L.M_FINAL_E2] = Z[FE2, i]
        out[L.M_FINAL_E3] = Z[FE3, i]
        out[L.M_FINAL_RERR] = Z[FRERR, i]
        last_out = int(Z[LAST_OUT, i])
        if last_out < 0:
            out[L.M_TIME_TO_RING] = 0.0
        elif last_out + 1 <= n:
            out[L.M_TIME_TO_RING] = (last_out + 1) * dt
        else:
            out[L.M_TIME_TO_RING] = NAN
        circ = 0.0
        if not dead:
            swept = (Z[ANG_PREV, i] + Z[CORR, i]) - Z[ANG_FIRST, i]
            if math.isfinite(swept) and swept != 0.0:
                circ = 1.0 if swept > 0.0 else -1.0
        out[L.M_CIRCULATION] = circ
        out[L.M_DIVERGED_AT] = died
        F[m, 0] = Z[X, i]
        F[m, 1] = Z[Y, i]
        F[m, 2] = Z[TH, i]
        F[m, 3] = Z[SA, i]
        F[m, 4] = Z[SB, i] if vdp else 0.0


def block_plan(P, valid):  # type: ignore[no-untyped-def]
    """Group valid members by kind into blocks of ``LANES``: (idx (B, LANES), counts (B,))."""
    keys = (P[:, L.REF_KIND] * 100 + P[:, L.SIGN_MODE] * 10 + P[:, L.DIST_KIND]).astype(np.int64)
    members = np.flatnonzero(valid)
    order = members[np.argsort(keys[members], kind="stable")]
    blocks = []
    counts = []
    start = 0
    while start < order.size:
        key = keys[order[start]]
        stop = start
        while stop < order.size and stop - start < LANES and keys[order[stop]] == key:
            stop += 1
        chunk = order[start:stop]
        pad = np.full(LANES, chunk[-1], dtype=np.int64)
        pad[: chunk.size] = chunk
        blocks.append(pad)
        counts.append(chunk.size)
        start = stop
    if not blocks:
        return np.zeros((0, LANES), dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.stack(blocks), np.asarray(counts, dtype=np.int64)


def run_blocks(P, Q0, S0, table, tstart, tlen, blocks, counts, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Every block; ``prange`` is bound to ``numba.prange`` when compiled."""
    for b in prange(blocks.shape[0]):
        block(P, Q0, S0, table, blocks[b], counts[b], tstart, tlen, n, dt, sub, radius, M, F)


def run_blocks_serial(P, Q0, S0, table, tstart, tlen, blocks, counts, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Every block on the calling thread.

    A separate function from :func:`run_blocks` because numba's disk cache keys
    entries by function and signature, not by the ``parallel`` flag.
    """
    for b in range(blocks.shape[0]):
        block(P, Q0, S0, table, blocks[b], counts[b], tstart, tlen, n, dt, sub, radius, M, F)


prange = range
block = run_block
