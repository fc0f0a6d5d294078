# mypy: allow-untyped-defs
"""The environments' step, scalar code: one source for the single and the vector env.

Both :class:`ringnav.envs.RingEntryEnv` and :class:`ringnav.envs.RingEntryVectorEnv`
call :func:`reset_envs` and :func:`step_envs` on arrays, one row per environment
(the single env is the vector env with one row). Each row's episode is the
sampled-data loop of :mod:`ringnav.batch.stepper`: ``step_envs`` does one
:func:`~ringnav.batch.stepper.step` per environment with the agent's action as an
:class:`~ringnav.batch.stepper.Action` (a residual on the paper's law, or the whole
input), then samples the next state without an action (the errors (22), the
reference and the law's output the agent observes). Nothing else steps the model.

The state of an environment is the stepper's :class:`~ringnav.batch.stepper.State`
flattened into a row of floats (:func:`state_row`, :func:`row_state`, generated
from the named tuples' fields, so a field added to the stepper's state travels
without an edit here), followed by the law's output at the current sample
(:data:`LAW_V`, :data:`LAW_W`).

Observation (:data:`OBSERVATION`), reward and termination are written here once.
Plain Python; :mod:`ringnav.envs.kernel_numba` compiles it with the batch kernels'
binding, :data:`interpreted_reset` and :data:`interpreted_step` run it as it is.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from ringnav.batch.closed_loop import Table, exit_start
from ringnav.batch.layout import DSIGN
from ringnav.batch.stepper import NO_ACTION, Action, Run, State, init, prepare, sample, step
from ringnav.core.elementary import SCALAR, atan2, cos, hypot, rebind, sin, wrap
from ringnav.metrics.stream import MetricsState, metrics_init

#: What an observation holds, in order (robot frame for the errors).
OBSERVATION: tuple[tuple[str, str, str], ...] = (
    ("e1", "m", "along-track error (22): the reference ahead of the robot"),
    ("e2", "m", "cross-track error (22): the reference to the robot's left"),
    ("sin_e3", "1", "sine of the heading error e3 (22)"),
    ("cos_e3", "1", "cosine of the heading error e3 (22)"),
    ("v_r", "m/s", "reference speed (19)"),
    ("omega_r", "rad/s", "reference turn rate (21)"),
    ("v_law", "m/s", "the paper's law (26)-(27) at this sample, after the input limits"),
    ("omega_law", "rad/s", "the paper's law's turn rate, after the input limits"),
    ("ring_error", "m", "distance to the ring's centre minus the ring's radius"),
    ("progress", "rad", "polar angle travelled along the circulation since the start"),
)
N_OBS = len(OBSERVATION)
#: Every observation lies in [-OBS_BOUND, OBS_BOUND] (clipped; the run diverges beyond
#: 1e6 m, the default sim.divergence_radius).
OBS_BOUND = 1.0e6


class Weights(NamedTuple):
    """The reward's weights (docs/LEARNING.md): per second of tracking error, per
    radian of progress along the ring, per unit of effort, and the divergence penalty."""

    position: float
    heading: float
    effort: float
    progress: float
    diverged: float


def _leaves(value: Any, path: str) -> list[tuple[str, str]]:
    """``(expression, kind)`` of each scalar in ``value``, in order: kind ``"b"`` for a
    bool, ``"f"`` for a float."""
    if isinstance(value, tuple):
        out: list[tuple[str, str]] = []
        names = getattr(value, "_fields", None)
        for i, item in enumerate(value):
            out += _leaves(item, f"{path}.{names[i]}" if names else f"{path}[{i}]")
        return out
    return [(path, "b" if isinstance(value, bool) else "f")]


def _build(value: Any, leaves: list[tuple[str, str]], at: list[int]) -> str:
    """The expression that rebuilds ``value``'s type from the row ``r``."""
    if isinstance(value, tuple):
        parts = [_build(item, leaves, at) for item in value]
        name = type(value).__name__ if hasattr(value, "_fields") else ""
        return f"{name}({', '.join(parts)}{',' if not name and len(parts) == 1 else ''})"
    i = at[0]
    at[0] += 1
    return f"r[{i}] > 0.5" if leaves[i][1] == "b" else f"r[{i}]"


def _codec() -> tuple[Any, Any, int]:
    """``state_row(st, r)``, ``row_state(r)`` and the row's width, generated from a
    :class:`~ringnav.batch.stepper.State` (its fields and those of its named tuples)."""
    ex = exit_start((False, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0, 0.0)
    template = State(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ex, True, metrics_init(0.0))
    leaves = _leaves(template, "st")
    put = [
        f"    r[{i}] = 1.0 if {e} else 0.0" if k == "b" else f"    r[{i}] = {e}"
        for i, (e, k) in enumerate(leaves)
    ]
    source = (
        "def state_row(st, r):\n"
        + "\n".join(put)
        + "\n\n\ndef row_state(r):\n"
        + f"    return {_build(template, leaves, [0])}\n"
    )
    scope: dict[str, Any] = {"__name__": __name__, "State": State, "MetricsState": MetricsState}
    exec(compile(source, f"<{__name__} state codec>", "exec"), scope)
    return scope["state_row"], scope["row_state"], len(leaves)


state_row, row_state, N_STATE = _codec()
#: Columns after the stepper's state: the law's ``(v, omega)`` at the current sample and
#: the progress along the ring since the start, rad.
LAW_V, LAW_W, PROGRESS = N_STATE, N_STATE + 1, N_STATE + 2
#: Width of an environment's state row.
WIDTH = N_STATE + 3


class Batch(NamedTuple):
    """What the environments share or keep between episodes: packed rows ``P``
    (:mod:`ringnav.batch.layout`), the disturbance tables ``tab`` with each row's slice
    (``tstart``, ``tlen``) and the clock ``run``."""

    P: Any
    tab: Any
    tstart: Any
    tlen: Any
    run: Run


class Actions(NamedTuple):
    """One step's actions ``A`` (N, 2) in [-1, 1], times ``scale`` (m/s, rad/s); ``kind``
    an :class:`~ringnav.batch.stepper.Action` kind; the reward's ``weights``; which rows
    step (``active``; the others were just reset)."""

    A: Any
    kind: float
    scale: tuple[float, float]
    weights: Weights
    active: Any


class Buffers(NamedTuple):
    """The environments' state rows ``S`` (N, WIDTH), observations ``O`` (N, N_OBS),
    sample counters ``K``, rewards ``R``, terminated ``T`` and truncated ``U``."""

    S: Any
    O: Any
    K: Any
    R: Any
    T: Any
    U: Any


def observe(mb, st, smp, S, O):
    """Write the observation of the healthy state ``st`` (sampled as ``smp``) into ``O``,
    each value clipped to [-OBS_BOUND, OBS_BOUND], and the law's output into ``S``."""
    ring = mb.ring
    raw = (
        smp.e1, smp.e2, sin(smp.e3), cos(smp.e3), smp.vr, smp.wr, smp.v, smp.omega,
        hypot(st.x - ring.cx, st.y - ring.cy) - ring.rho, S[PROGRESS],
    )  # fmt: skip
    for j in range(N_OBS):
        O[j] = min(max(raw[j], -OBS_BOUND), OBS_BOUND)
    S[LAW_V] = smp.v
    S[LAW_W] = smp.omega


def reset_envs(b, Q0, S0, idx, out):
    """Start the episodes of rows ``idx`` from the poses ``Q0`` and reference starts
    ``S0`` (one row per environment): their state rows, first observations and counters."""
    for j in range(idx.shape[0]):
        i = idx[j]
        mb = prepare(b.P[i], Table(b.tab, b.tstart[i], b.tlen[i]), b.run)
        st = init(mb, Q0[i], S0[i])
        smp, _, _ = sample(mb, st, 0.0, NO_ACTION)
        state_row(st, out.S[i])
        out.S[i, PROGRESS] = 0.0
        observe(mb, st, smp, out.S[i], out.O[i])
        out.K[i] = 0


def advance_one(mb, dsign, k, action, scale, w, S, O):
    """One environment step from sample ``k`` (``dsign``: +1 clockwise, -1 counter-
    clockwise): ``(reward, terminated)``; the state row ``S`` and the observation ``O``
    then hold the next ones."""
    st = row_state(S)
    nxt, smp = step(mb, st, k, action)
    # effort: how far the applied input is from the law's, in units of the action's scale
    dv = (smp.v - S[LAW_V]) / scale[0]
    dw = (smp.omega - S[LAW_W]) / scale[1]
    ring = mb.ring
    phi0 = atan2(st.y - ring.cy, st.x - ring.cx)
    phi1 = atan2(nxt.y - ring.cy, nxt.x - ring.cx)
    gained = -dsign * wrap(phi1 - phi0)  # cw (dsign +1) turns the polar angle down
    state_row(nxt, S)
    S[PROGRESS] = S[PROGRESS] + gained
    if not nxt.alive:
        return -w.diverged, True
    pk, _, _ = sample(mb, nxt, (k + 1) * mb.run.dt, NO_ACTION)
    if not pk.ok:  # the observation stays the last healthy one
        return -w.diverged, True
    observe(mb, nxt, pk, S, O)
    cost = w.position * (pk.e1 * pk.e1 + pk.e2 * pk.e2) + w.heading * (1.0 - cos(pk.e3))
    cost = cost + w.effort * (dv * dv + dw * dw)
    return w.progress * gained - mb.run.dt * cost, False


def step_envs(b, a, out):
    """One step of every active environment (:class:`Actions` ``a``): rewards,
    terminated and truncated into ``out``; an inactive row gets 0, false and false."""
    for i in range(b.P.shape[0]):
        out.R[i] = 0.0
        out.T[i] = False
        out.U[i] = False
        if not a.active[i]:
            continue
        mb = prepare(b.P[i], Table(b.tab, b.tstart[i], b.tlen[i]), b.run)
        action = Action(a.kind, a.A[i, 0] * a.scale[0], a.A[i, 1] * a.scale[1])
        k = out.K[i]
        r, done = advance_one(mb, b.P[i, DSIGN], k, action, a.scale, a.weights, out.S[i], out.O[i])
        out.R[i] = r
        out.T[i] = done
        out.K[i] = k + 1
        out.U[i] = (not done) and k + 1 >= b.run.n


#: The same steps run by the interpreter, with the scalar elementary functions.
interpreted_reset = rebind(reset_envs, SCALAR)
interpreted_step = rebind(step_envs, SCALAR)
