"""One batch member, scalar code: the source of the compiled kernel.

:func:`run_member` is plain Python on floats (``math`` only), written so that
numba can compile it unchanged (:mod:`ringnav.batch.kernel_numba`). Run by the
interpreter it is the "plain Python loop" of the benchmark. Its operations, in
their order, are those of the single-run engine :func:`ringnav.sim.simulate`:
the reference (14)-(16), (19), (21) or the circle, the errors (22), the law
(26)-(27) with the sampled sign, a zero-order hold, and RK4 steps of the
unicycle (1)-(3) with the reference between samples. The metrics of
:func:`ringnav.metrics.compute_metrics` are accumulated sample by sample
instead of storing the time series.
"""

from __future__ import annotations

import math

from ringnav.batch.layout import (
    A1,
    A2,
    CX,
    CY,
    DIST_KIND,
    DIST_RANDOM,
    DIST_SINUSOID,
    DSIGN,
    EPS,
    HOLD,
    K1,
    K2,
    K3,
    KS,
    M_CIRCULATION,
    M_DIVERGED_AT,
    M_FINAL_E1,
    M_FINAL_E2,
    M_FINAL_E3,
    M_FINAL_RERR,
    M_IAE_E3,
    M_IAE_POS,
    M_PEAK_E1,
    M_PEAK_E2,
    M_PEAK_E3,
    M_PEAK_OMEGA,
    M_PEAK_POS,
    M_PEAK_V,
    M_TIME_TO_RING,
    M_ULT_E1,
    M_ULT_S3,
    MU,
    P1,
    P2,
    PHI,
    REF_KIND,
    REF_VDP,
    RHO,
    SIGN_EXPLICIT,
    SIGN_MODE,
    SIGN_SATURATION,
    W1,
    W2,
)
from ringnav.metrics import RING_TOLERANCE, TRANSIENT_WINDOW

PI = math.pi
TWO_PI = 2.0 * math.pi
NAN = math.nan

# Elementary functions for the member loop, accurate to 1 ulp (checked against
# ``math`` in the tests) and about three times faster than the C library's
# when compiled: sin and cos share one Cody-Waite reduction by pi/2 and fdlibm's
# kernels; atan2 is Cephes' rational approximation. They are plain Python here
# and compiled (inlined) with the member by :mod:`ringnav.batch.kernel_numba`.
_TWO_OVER_PI = 0.63661977236758134308
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
_P0, _P1, _P2 = -8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1
_P3, _P4 = -1.228866684490136173410e2, -6.485021904942025371773e1
_Q0, _Q1, _Q2 = 2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2
_Q3, _Q4 = 4.853903996359136964868e2, 1.945506571482613964425e2
_MOREBITS = 6.123233995736765886130e-17
_T3P8 = 2.41421356237309504880


def fast_sincos(x):  # type: ignore[no-untyped-def]
    """``(sin x, cos x)`` to 1 ulp for ``|x|`` up to about 1e6."""
    q = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - q * _PIO2_1) - q * _PIO2_2) - q * _PIO2_3
    z = r * r
    sp = r + (z * r) * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    poly = z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    cp = w + (((1.0 - w) - hz) + z * poly)
    # Quadrant without branches (they mispredict when members are interleaved):
    # n = 0: (s, c); 1: (c, -s); 2: (-s, -c); 3: (-c, s). Multiplying by +-1 is exact.
    n = int(q) & 3
    swap = (n & 1) == 1
    first = cp if swap else sp
    second = sp if swap else cp
    return first * (1.0 - (n & 2)), second * (1.0 - ((n + 1) & 2))


def fast_atan2(y, x):  # type: ignore[no-untyped-def]
    """``atan2(y, x)`` to 1 ulp (finite arguments)."""
    if x == 0.0:
        if y == 0.0:
            return math.copysign(PI, y) if math.copysign(1.0, x) < 0.0 else math.copysign(0.0, y)
        return math.copysign(0.5 * PI, y)
    u = y / x
    a = abs(u)
    if a > _T3P8:
        base = 0.5 * PI
        extra = _MOREBITS
        t = -1.0 / a
    elif a <= 0.66:
        base = 0.0
        extra = 0.0
        t = a
    else:
        base = 0.25 * PI
        extra = 0.5 * _MOREBITS
        t = (a - 1.0) / (a + 1.0)
    z = t * t
    p = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    qq = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    r = base + ((t * (z * p / qq) + t) + extra)
    if u < 0.0:
        r = -r
    if x < 0.0:
        r = r + PI if math.copysign(1.0, y) > 0.0 else r - PI
    return r


def fast_wrap(a):  # type: ignore[no-untyped-def]
    """``a`` wrapped to (-pi, pi]: ``pi - mod(pi - a, 2 pi)`` without ``fmod``."""
    u = PI - a
    m = u - TWO_PI * math.floor(u / TWO_PI)
    if m < 0.0:
        m += TWO_PI
    elif m >= TWO_PI:
        m -= TWO_PI
    return PI - m


def run_member(p, q0, s0, table, tstart, tlen, n, dt, sub, radius, m_out, f_out):  # type: ignore[no-untyped-def]
    """Simulate one member and write its metrics row ``m_out`` and final state ``f_out``.

    Parameters
    ----------
    p : array (N_PARAMS,)
        The member's packed parameters (:mod:`ringnav.batch.layout`).
    q0 : array (3,)
        Robot start pose.
    s0 : array (2,)
        Reference start state (the circle uses the first value, its phase).
    table : array (M, 2)
        All members' random-disturbance tables, concatenated.
    tstart, tlen : int
        Where this member's table starts in ``table`` and its length.
    n, dt, sub, radius
        Control periods, period (s), RK4 steps per period, divergence radius (m).
    """
    vdp = p[REF_KIND] == REF_VDP
    mu = p[MU]
    eps = p[EPS]
    rho = p[RHO]
    cx = p[CX]
    cy = p[CY]
    sgn = p[DSIGN]  # +1 cw, -1 ccw
    k1 = p[K1]
    k2 = p[K2]
    k3 = p[K3]
    ks = p[KS]
    mode = p[SIGN_MODE]
    phi = p[PHI]
    dkind = p[DIST_KIND]
    a1 = p[A1]
    a2 = p[A2]
    w1 = p[W1]
    w2 = p[W2]
    p1 = p[P1]
    p2 = p[P2]
    hold = p[HOLD]

    rho2 = rho**2
    smu = sgn * mu
    nsmu = -sgn * mu
    eps2 = eps**2
    mu2 = mu**2
    csgn = -sgn  # circle: +1 for ccw
    c_off = csgn * PI / 2.0
    c_vr = rho * mu * 1.0
    c_wr = csgn * mu * 1.0
    c_rate = -sgn * mu
    h = dt / sub
    half_h = 0.5 * h
    sixth_h = h / 6.0
    tol = RING_TOLERANCE * rho

    x = q0[0]
    y = q0[1]
    th = q0[2]
    sa = s0[0]
    sb = s0[1]

    pk_v = -math.inf
    pk_w = -math.inf
    pk_e1 = -math.inf
    pk_e2 = -math.inf
    pk_e3 = -math.inf
    pk_pos = -math.inf
    ult_e1 = -math.inf
    ult_s3 = -math.inf
    half = n // 2
    iae_pos = 0.0
    c_pos = 0.0
    iae_e3 = 0.0
    c_e3 = 0.0
    last_out = -1
    n_samples = n + 1
    tail = n_samples - max(2, n_samples // 10)
    ang_first = 0.0
    ang_prev = 0.0
    corr = 0.0
    died_at = NAN
    fe1 = NAN
    fe2 = NAN
    fe3 = NAN
    frerr = NAN

    for k in range(n + 1):
        t = k * dt
        # Reference signals at the sample.
        if vdp:
            xr = sa
            yr = sb
            rx = sa - cx
            ry = sb - cy
            r2 = rx * rx + ry * ry
            delta = r2 - rho2
            fx = smu * ry
            fy = nsmu * rx - eps * delta * ry
            thr = fast_atan2(fy, fx)
            vr = math.hypot(fx, fy)
            num = mu * (2.0 * eps2 * delta * ry**4 - sgn * mu * eps * rx * ry * delta - mu2 * r2)
            den = mu2 * r2 + 2.0 * sgn * mu * eps * rx * ry * delta + eps2 * delta**2 * ry**2
            wr = sgn * num / den
        else:
            sn_a, cs_a = fast_sincos(sa)
            xr = cx + rho * cs_a
            yr = cy + rho * sn_a
            thr = fast_wrap(sa + c_off)
            vr = c_vr
            wr = c_wr
        # Body-frame errors (22).
        ddx = xr - x
        ddy = yr - y
        s, c = fast_sincos(th)
        e1 = c * ddx + s * ddy
        e2 = -s * ddx + c * ddy
        e3 = fast_wrap(thr - th)
        # The law (26)-(27) with the sampled sign(e1).
        s3, c3 = fast_sincos(e3)
        om = wr + k2 * vr * e2 + k3 * s3
        e1u = e1
        if mode == SIGN_EXPLICIT:
            sg = 1.0 if e1 > 0.0 else (-1.0 if e1 < 0.0 else 0.0)
        elif mode == SIGN_SATURATION:
            sg = min(max(e1 / phi, -1.0), 1.0)
        else:
            # The implicit law uses the control period dt (not the RK4 step).
            pred = e1 + dt * e2 * om
            sg = min(max(pred / (dt * ks), -1.0), 1.0)
            e1u = (pred - dt * ks * sg) / (1.0 + dt * k1)
        v = k1 * e1u + ks * sg + vr * c3
        # Health: finite and inside the divergence radius.
        ok = (
            math.isfinite(x)
            and math.isfinite(y)
            and math.isfinite(th)
            and math.isfinite(v)
            and math.isfinite(om)
            and math.isfinite(xr)
            and math.isfinite(yr)
        )
        # |x| + |y| < radius implies hypot(x, y) < radius: skip most hypot calls.
        if ok and not abs(x) + abs(y) < radius:
            ok = math.hypot(x, y) < radius
        if ok and not abs(xr) + abs(yr) < radius:
            ok = math.hypot(xr, yr) < radius
        if not ok:
            died_at = t
            last_out = n
            break
        # Streamed metrics of this sample.
        ae1 = abs(e1)
        ae2 = abs(e2)
        ae3 = abs(e3)
        pos = ae1 + ae2
        pk_v = max(pk_v, abs(v))
        pk_w = max(pk_w, abs(om))
        pk_e1 = max(pk_e1, ae1)
        pk_e2 = max(pk_e2, ae2)
        pk_e3 = max(pk_e3, ae3)
        pk_pos = max(pk_pos, pos)
        if k >= half:
            ult_e1 = max(ult_e1, ae1)
            ult_s3 = max(ult_s3, abs(s3))
        if t < TRANSIENT_WINDOW:
            # Neumaier-compensated sums (as exact as numpy's pairwise sum).
            tmp = iae_pos + pos
            if abs(iae_pos) >= pos:
                c_pos += (iae_pos - tmp) + pos
            else:
                c_pos += (pos - tmp) + iae_pos
            iae_pos = tmp
            tmp = iae_e3 + ae3
            if abs(iae_e3) >= ae3:
                c_e3 += (iae_e3 - tmp) + ae3
            else:
                c_e3 += (ae3 - tmp) + iae_e3
            iae_e3 = tmp
        rerr = abs(math.hypot(x - cx, y - cy) - rho)
        if not rerr < tol:
            last_out = k
        if k >= tail:
            ang = fast_atan2(y - cy, x - cx)
            if k == tail:
                ang_first = ang
            else:
                dd = ang - ang_prev
                ddmod = ((dd + PI) % TWO_PI) - PI
                if ddmod == -PI and dd > 0.0:
                    ddmod = PI
                if abs(dd) >= PI:
                    corr += ddmod - dd
            ang_prev = ang
        if k == n:
            fe1 = ae1
            fe2 = ae2
            fe3 = ae3
            frerr = rerr
            break
        # Zero-order hold of (v, om); RK4 of robot and reference between samples.
        d1 = 0.0
        d2 = 0.0
        for j in range(sub):
            tau = t + j * h
            zt = th
            za = sa
            zb = sb
            ax = 0.0
            ay = 0.0
            at = 0.0
            aa = 0.0
            ab = 0.0
            for stage in range(4):
                if stage == 0:
                    ts = tau
                elif stage == 3:
                    ts = tau + h
                else:
                    ts = tau + 0.5 * h
                if dkind == DIST_SINUSOID and stage != 2:  # stage 2 reuses stage 1's time
                    d1 = a1 * fast_sincos(w1 * ts + p1)[0]
                    d2 = a2 * fast_sincos(w2 * ts + p2)[0]
                elif dkind == DIST_RANDOM and stage != 2:
                    idx = min(max(math.floor(ts / hold), 0), tlen - 1) + tstart
                    d1 = table[idx, 0]
                    d2 = table[idx, 1]
                elif dkind != DIST_SINUSOID and dkind != DIST_RANDOM:
                    d1 = 0.0
                    d2 = 0.0
                speed = v + d1
                sz, cz = fast_sincos(zt)
                kx = speed * cz
                ky = speed * sz
                kt = om + d2
                if vdp:
                    rx = za - cx
                    ry = zb - cy
                    delta = rx * rx + ry * ry - rho2
                    ka = smu * ry
                    kb = nsmu * rx - eps * delta * ry
                else:
                    ka = c_rate
                    kb = 0.0
                if stage == 0:
                    ax, ay, at, aa, ab = kx, ky, kt, ka, kb
                    bx, by, bt, ba, bb = kx, ky, kt, ka, kb
                elif stage == 1:
                    bx, by, bt, ba, bb = kx, ky, kt, ka, kb
                elif stage == 2:
                    bx, by, bt, ba, bb = bx + kx, by + ky, bt + kt, ba + ka, bb + kb
                if stage == 0 or stage == 1:
                    zt = th + half_h * kt
                    za = sa + half_h * ka
                    zb = sb + half_h * kb
                elif stage == 2:
                    zt = th + h * kt
                    za = sa + h * ka
                    zb = sb + h * kb
                else:
                    x = x + sixth_h * (ax + 2.0 * bx + kx)
                    y = y + sixth_h * (ay + 2.0 * by + ky)
                    th = th + sixth_h * (at + 2.0 * bt + kt)
                    sa = sa + sixth_h * (aa + 2.0 * ba + ka)
                    sb = sb + sixth_h * (ab + 2.0 * bb + kb)
        th = fast_wrap(th)
        if not vdp:
            sa = fast_wrap(sa)

    m_out[M_PEAK_V] = pk_v if pk_v > -math.inf else NAN
    m_out[M_PEAK_OMEGA] = pk_w if pk_w > -math.inf else NAN
    m_out[M_PEAK_E1] = pk_e1 if pk_e1 > -math.inf else NAN
    m_out[M_PEAK_E2] = pk_e2 if pk_e2 > -math.inf else NAN
    m_out[M_PEAK_E3] = pk_e3 if pk_e3 > -math.inf else NAN
    m_out[M_PEAK_POS] = pk_pos if pk_pos > -math.inf else NAN
    dead = not math.isnan(died_at)
    m_out[M_ULT_E1] = NAN if dead or ult_e1 == -math.inf else ult_e1
    m_out[M_ULT_S3] = NAN if dead or ult_s3 == -math.inf else ult_s3
    early_death = died_at < TRANSIENT_WINDOW
    m_out[M_IAE_POS] = NAN if early_death else (iae_pos + c_pos) * dt
    m_out[M_IAE_E3] = NAN if early_death else (iae_e3 + c_e3) * dt
    m_out[M_FINAL_E1] = fe1
    m_out[M_FINAL_E2] = fe2
    m_out[M_FINAL_E3] = fe3
    m_out[M_FINAL_RERR] = frerr
    if last_out < 0:
        m_out[M_TIME_TO_RING] = 0.0
    elif last_out + 1 <= n:
        m_out[M_TIME_TO_RING] = (last_out + 1) * dt
    else:
        m_out[M_TIME_TO_RING] = NAN
    circ = 0.0
    if math.isnan(died_at):
        swept = (ang_prev + corr) - ang_first
        if math.isfinite(swept) and swept != 0.0:
            circ = 1.0 if swept > 0.0 else -1.0
    m_out[M_CIRCULATION] = circ
    m_out[M_DIVERGED_AT] = died_at
    f_out[0] = x
    f_out[1] = y
    f_out[2] = th
    f_out[3] = sa
    f_out[4] = sb if vdp else 0.0


#: Bound to ``numba.prange`` in the compiled copy of :func:`run_members_parallel`.
prange = range
member = run_member


def run_members(P, Q0, S0, table, tstart, tlen, valid, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Every valid member in turn."""
    for i in range(P.shape[0]):
        if valid[i]:
            member(P[i], Q0[i], S0[i], table, tstart[i], tlen[i], n, dt, sub, radius, M[i], F[i])


def run_members_parallel(P, Q0, S0, table, tstart, tlen, valid, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Every valid member, in parallel once compiled."""
    for i in prange(P.shape[0]):
        if valid[i]:
            member(P[i], Q0[i], S0[i], table, tstart[i], tlen[i], n, dt, sub, radius, M[i], F[i])


def run_members_python(P, Q0, S0, table, tstart, tlen, valid, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Every valid member through the interpreter (the benchmark's plain Python loop)."""
    for i in range(P.shape[0]):
        if valid[i]:
            run_member(
                P[i], Q0[i], S0[i], table, tstart[i], tlen[i], n, dt, sub, radius, M[i], F[i]
            )
