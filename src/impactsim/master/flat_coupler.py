"""The exchange and macro steps of `Coupler` + `jacobi_step` / `gauss_seidel_step` for systems
of Co-Simulation FMUs, without per-step Python overhead: all outputs live in one flat array Y
and all inputs in one flat array U, the FMI calls write to and read from slices of these
arrays through raw ctypes function pointers (no fmpy wrapper, no argument conversion), and the
exchange is a static plan of fancy-index assignments.

The generic classes remain the specification: the results are bit for bit the same (tested),
this is only faster (a macro step of two FMUs costs about 10 FMI calls and ~15 us of Python).
`FlatCoupler` offers what `run_adaptive` needs of a Coupler (t, y, order, save/restore/
discard), so the adaptive loop uses it too; `run_flat_fixed` is the fixed-step loop with
results written into a preallocated block. Used when every slave is a CsSlave and no power
bond is monitored (the energy residual needs the generic step's end-of-step values).
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .coupling import Coupler, StepEnd
from .fixed_step import Progress
from .fmu_slave import CsSlave
from .result import Recorder

_DP = ctypes.POINTER(ctypes.c_double)


def _ptr(a: np.ndarray, offset: int) -> Any:
    return ctypes.cast(a.ctypes.data + 8 * offset, _DP)


@dataclass
class _Fmu:
    """Raw call handles of one slave and where its values sit in U and Y."""

    name: str
    slave: CsSlave
    i0: int
    i1: int
    o0: int
    o1: int
    src: np.ndarray  # flat Y indices feeding ...
    dst: np.ndarray  # ... these flat U indices
    set_u: Callable[[], int]
    get_y: Callable[[], int]
    set_du: Callable[[], int] | None
    do_step: Callable[[float, float], int]


def _handles(s: CsSlave, i0: int, o0: int, u: np.ndarray, y: np.ndarray,
             du: np.ndarray) -> dict[str, Any]:
    f = s.fmu._functions
    comp = s.fmu.component
    ni, no = len(s.inputs), len(s.outputs)
    vr_in, vr_out = s._in.vr, s._out.vr
    pu, py, pdu = _ptr(u, i0), _ptr(y, o0), _ptr(du, i0)
    set_du: Callable[[], int] | None = None
    if s.fmi3:
        set_real, get_real, step = f["fmi3SetFloat64"], f["fmi3GetFloat64"], f["fmi3DoStep"]
        flags = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())
        refs = [ctypes.byref(x) for x in flags]

        def set_u() -> int:
            return set_real(comp, vr_in, ni, pu, ni) if ni else 0

        def get_y() -> int:
            return get_real(comp, vr_out, no, py, no) if no else 0

        def do_step(t: float, h: float) -> int:
            st = step(comp, t, h, False, *refs)
            return 3 if st <= 1 and flags[1].value else st  # terminate requested: a failure
    else:
        set_real, get_real, step = f["fmi2SetReal"], f["fmi2GetReal"], f["fmi2DoStep"]
        set_der = f["fmi2SetRealInputDerivatives"]
        order = (ctypes.c_int * max(1, ni))(*([1] * ni))

        def set_u() -> int:
            return set_real(comp, vr_in, ni, pu) if ni else 0

        def get_y() -> int:
            return get_real(comp, vr_out, no, py) if no else 0

        def do_step(t: float, h: float) -> int:
            return step(comp, t, h, 0)

        def set_du_fn() -> int:
            return set_der(comp, vr_in, ni, order, pdu)

        if ni and s.can_extrapolate:
            set_du = set_du_fn
    return {"set_u": set_u, "get_y": get_y, "set_du": set_du, "do_step": do_step}


def usable(c: Coupler) -> bool:
    return all(type(s) is CsSlave for s in c.slaves.values())


@dataclass
class FlatSnapshot:
    states: list[Any]
    U: np.ndarray
    Y: np.ndarray
    U_prev: np.ndarray
    t: float
    t_prev: float | None


class FlatCoupler:
    """Takes over a freshly resolved Coupler (its slaves, wiring, values)."""

    def __init__(self, c: Coupler, algorithm: str) -> None:
        self.w = c.w
        self.order = c.order
        self.consistent = c.consistent
        self.gs = algorithm == "gauss_seidel"
        names = c.w.names
        ni = no = 0
        self.offs_i, self.offs_o = {}, {}
        for n in names:
            self.offs_i[n], self.offs_o[n] = ni, no
            ni += len(c.slaves[n].inputs)
            no += len(c.slaves[n].outputs)
        self.U, self.Y = np.zeros(max(1, ni)), np.zeros(max(1, no))
        self.U_prev, self.dU = np.zeros_like(self.U), np.zeros_like(self.U)
        self.Y_step = np.zeros_like(self.Y)
        self.fm: dict[str, _Fmu] = {}
        for n in names:
            s = c.slaves[n]
            assert isinstance(s, CsSlave)
            src, dst = [], []
            for lk in c.w.links[n]:
                src += [self.offs_o[lk.src] + int(i) for i in lk.src_idx]
                dst += [self.offs_i[n] + int(i) for i in lk.dst_idx]
            f = _Fmu(n, s, self.offs_i[n], self.offs_i[n] + len(s.inputs), self.offs_o[n],
                     self.offs_o[n] + len(s.outputs), np.array(src, dtype=np.intp),
                     np.array(dst, dtype=np.intp),
                     **_handles(s, self.offs_i[n], self.offs_o[n], self.U, self.Y, self.dU))
            self.fm[n] = f
            self.U[f.i0:f.i1] = c.u[n]
            self.Y[f.o0:f.o1] = c.y[n]
            if c.u_prev is not None:
                self.U_prev[f.i0:f.i1] = c.u_prev[n]
        # views: `y` reads like Coupler.y and follows every update of Y
        self.y = {n: self.Y[f.o0:f.o1] for n, f in self.fm.items()}
        self.u = {n: self.U[f.i0:f.i1] for n, f in self.fm.items()}
        # inputs as the slaves saw them at the end of the last step (held or extrapolated)
        self.U_end = np.zeros_like(self.U)
        self.end = StepEnd({n: self.U_end[f.i0:f.i1] for n, f in self.fm.items()}, self.y)
        self.t, self.t_prev = c.t, c.t_prev
        self._states: list[Any] = []
        self.linked = [self.fm[n] for n in names if self.fm[n].dst.size]
        self.steps = [self.fm[n] for n in (c.w.gs_order if self.gs else names)]
        self.sources = {n: {lk.src for lk in c.w.links[n]} for n in names}
        self._plan = [(f, f.set_u if (not self.consistent and f.dst.size) else None, f.set_du,
                       f.do_step, f.slave) for f in self.steps]
        # the exchange of Coupler.resolve as a static plan: in feedthrough order a slave whose
        # outputs depend on its inputs gets them before its outputs are read; a slave with a
        # source evaluated after it, or without feedthrough (its inputs only matter for the
        # next step), gets its final inputs afterwards
        pos = {n: k for k, n in enumerate(c.w.resolve_order)}
        self.first = [(self.fm[n], c.w.feeds_through.get(n, True) and self.fm[n].dst.size > 0)
                      for n in c.w.resolve_order]
        self.late = [(self.fm[n], c.w.feeds_through.get(n, True))
                     for n in c.w.resolve_order if self.fm[n].dst.size and (
                         not c.w.feeds_through.get(n, True)
                         or any(pos[lk.src] > pos[n] for lk in c.w.links[n]))]

    @staticmethod
    def fail(f: _Fmu, what: str, t: float) -> Exception:
        return f.slave.fail(what, time=t)

    def check_y(self, t: float) -> None:
        if not math.isfinite(sum(self.Y.tolist())):
            for f in self.fm.values():
                f.slave.time = t
                f.slave.checked(f.slave.outputs, self.Y[f.o0:f.o1].copy(), "output")

    def resolve(self, t: float) -> None:
        U, Y = self.U, self.Y
        for f, set_first in self.first:
            if set_first:
                U[f.dst] = Y[f.src]
                if f.set_u() > 1:
                    raise self.fail(f, "setting inputs", t)
            if f.get_y() > 1:
                raise self.fail(f, "reading outputs", t)
        for f, reread in self.late:
            U[f.dst] = Y[f.src]
            if f.set_u() > 1:
                raise self.fail(f, "setting inputs", t)
            # outputs no one reads may depend on these inputs: record them right
            if reread and f.get_y() > 1:
                raise self.fail(f, "reading outputs", t)

    def _gs_inputs(self, f: _Fmu, stepped: set[str], have_slope: bool, t: float,
                   h: float) -> None:
        """Gauss-Seidel: inputs from sources that stepped already are their end-of-step
        outputs, interpolated across the step (order 1) or held from the step start."""
        U = self.U
        fresh = np.zeros(f.i1 - f.i0, dtype=bool)
        target = U[f.i0:f.i1].copy()
        for lk in self.w.links[f.name]:
            if lk.src in stepped:
                fresh[lk.dst_idx] = True
                target[lk.dst_idx] = self.Y_step[self.fm[lk.src].o0 + lk.src_idx]
        u0 = U[f.i0:f.i1]
        if self.order >= 1 and f.set_du is not None:
            if not self.consistent and f.set_u() > 1:
                raise self.fail(f, "setting inputs", t)
            slope = self.dU[f.i0:f.i1] if have_slope else np.zeros(f.i1 - f.i0)
            self.dU[f.i0:f.i1] = np.where(fresh, (target - u0) / h, slope)
            self.U_end[f.i0:f.i1] = u0 + self.dU[f.i0:f.i1] * h
            if f.set_du() > 1:
                raise self.fail(f, "setting input derivatives", t)
        else:
            saved = u0.copy()
            U[f.i0:f.i1] = np.where(fresh, target, u0)
            self.U_end[f.i0:f.i1] = U[f.i0:f.i1]
            st = f.set_u()
            U[f.i0:f.i1] = saved
            if st > 1:
                raise self.fail(f, "setting inputs", t)

    def jacobi_fixed(self, h: float, t_next: float) -> None:
        """The Jacobi step of `step` for the fixed-step loop, with the calls unrolled into a
        precomputed plan and no end-of-step inputs (the error estimates need those)."""
        U, Y = self.U, self.Y
        t, t_prev = self.t, self.t_prev
        if self.order >= 1 and t_prev is not None and t > t_prev:
            np.subtract(U, self.U_prev, out=self.dU)
            self.dU /= t - t_prev
            slope = True
        else:
            slope = False
        for f, set_u, set_du, do_step, slave in self._plan:
            if set_u is not None and set_u() > 1:
                raise self.fail(f, "setting inputs", t)
            if slope and set_du is not None and set_du() > 1:
                raise self.fail(f, "setting input derivatives", t)
            if do_step(t, h) > 1:
                raise self.fail(f, f"doStep(t={t:.9g}, h={h:.3g})", t)
            slave.time = t_next
        self.U_prev[:] = U
        self.t_prev, self.t = t, t_next
        if self.consistent:
            self.resolve(t_next)
        else:
            for f in self.steps:
                if f.get_y() > 1:
                    raise self.fail(f, "reading outputs", t_next)
            for f in self.linked:
                U[f.dst] = Y[f.src]
        if not math.isfinite(sum(Y.tolist())):
            self.check_y(t_next)

    def step(self, h: float, t_next: float | None = None) -> StepEnd:
        """One macro step of size h (ending exactly at t_next if given). Returns the inputs
        as applied at the step end (views, valid until the next step) and the outputs."""
        U, Y = self.U, self.Y
        t, t_prev = self.t, self.t_prev
        t_next = t + h if t_next is None else t_next
        have_slope = self.order >= 1 and t_prev is not None and t > t_prev
        if have_slope:
            np.subtract(U, self.U_prev, out=self.dU)
            self.dU /= t - t_prev
        self.U_end[:] = U
        stepped: set[str] = set()
        for f in self.steps:
            if self.gs and f.dst.size and (self.sources[f.name] & stepped):
                self._gs_inputs(f, stepped, have_slope, t, h)
            else:
                if not self.consistent and f.dst.size and f.set_u() > 1:
                    raise self.fail(f, "setting inputs", t)
                if have_slope and f.set_du is not None:
                    self.U_end[f.i0:f.i1] += self.dU[f.i0:f.i1] * h
                    if f.set_du() > 1:
                        raise self.fail(f, "setting input derivatives", t)
            if f.do_step(t, h) > 1:
                raise self.fail(f, f"doStep(t={t:.9g}, h={h:.3g})", t)
            f.slave.time = t_next
            if self.gs:
                if f.get_y() > 1:
                    raise self.fail(f, "reading outputs", t_next)
                self.Y_step[f.o0:f.o1] = Y[f.o0:f.o1]
                stepped.add(f.name)
        self.U_prev[:] = U
        self.t_prev, self.t = t, t_next
        if self.consistent:
            self.resolve(t_next)
        else:
            if not self.gs:
                for f in self.steps:
                    if f.get_y() > 1:
                        raise self.fail(f, "reading outputs", t_next)
            for f in self.linked:  # inputs of the next step: outputs as read after this one
                U[f.dst] = Y[f.src]
        self.check_y(t_next)
        return self.end

    # ---- rollback ----------------------------------------------------------------------------
    # One snapshot at a time (all run_adaptive needs): every save overwrites the same FMU
    # state objects (FMI: get into an existing state updates it), so a step costs no
    # allocation; free_states releases them at the end of the run.
    def save(self) -> FlatSnapshot:
        if not self._states:
            self._states = [f.slave.get_fmu_state() for f in self.steps]
        else:
            for f, st in zip(self.steps, self._states, strict=True):
                fn = f.slave.fmu._functions["fmi3GetFMUState" if f.slave.fmi3
                                            else "fmi2GetFMUstate"]
                if fn(f.slave.fmu.component, ctypes.byref(st)) > 1:
                    raise self.fail(f, "getting the FMU state", self.t)
        return FlatSnapshot(self._states, self.U.copy(), self.Y.copy(), self.U_prev.copy(),
                            self.t, self.t_prev)

    def restore(self, snap: FlatSnapshot) -> None:
        for f, st in zip(self.steps, snap.states, strict=True):
            fn = f.slave.fmu._functions["fmi3SetFMUState" if f.slave.fmi3
                                        else "fmi2SetFMUstate"]
            if fn(f.slave.fmu.component, st) > 1:
                raise self.fail(f, "setting the FMU state", self.t)
            f.slave.time = snap.t
        self.U[:], self.Y[:], self.U_prev[:] = snap.U, snap.Y, snap.U_prev
        self.t, self.t_prev = snap.t, snap.t_prev

    def discard(self, snap: FlatSnapshot) -> None:
        """Nothing to free: the state objects are reused by the next save."""

    def keep(self) -> FlatSnapshot:
        """A snapshot with FMU states of its own (not reused by `save`): free it with
        `release`."""
        return FlatSnapshot([f.slave.get_fmu_state() for f in self.steps], self.U.copy(),
                            self.Y.copy(), self.U_prev.copy(), self.t, self.t_prev)

    def release(self, snap: FlatSnapshot) -> None:
        for f, st in zip(self.steps, snap.states, strict=True):
            f.slave.free_fmu_state(st)

    def free_states(self) -> None:
        if not self._states:  # never saved (a fixed-step run, or the loop in C)
            return
        for f, st in zip(self.steps, self._states, strict=True):
            f.slave.free_fmu_state(st)
        self._states = []


def flat_step(c: FlatCoupler, h: float) -> StepEnd:
    """`StepFn` for run_adaptive."""
    return c.step(h)


def run_flat_fixed(c: FlatCoupler, rec: Recorder, t1: float, h: float,
                   progress: Progress) -> dict[str, Any]:
    # recording: exchanged outputs straight from Y, other variables read from the FMUs
    yk = np.array([k for k, _, _ in rec._from_y], dtype=np.intp)
    yi = np.array([c.offs_o[inst] + i for _, inst, i in rec._from_y], dtype=np.intp)
    reads = list(rec._from_fmu.items())
    n_steps = max(1, math.ceil((t1 - c.t) / h - 1e-9))
    t0 = c.t
    rows = np.empty((n_steps + 1, len(rec.refs)))
    stop = rec.stop
    stop_k = rec.refs.index(stop.signal) if stop is not None else -1

    def record(k: int, t: float) -> bool:
        row = rows[k]
        row[yk] = c.Y[yi]
        for inst, (ks, vrs) in reads:
            row[ks] = rec._read(inst, vrs)
        return stop is not None and rec.clock.reached(t, float(row[stop_k]))

    done = 0
    stopped = record(0, t0)
    step = c.step if c.gs else c.jacobi_fixed
    # common case: every recorded signal is an exchanged output, so a row is a copy of Y
    whole_y = not reads and (stop is None or stop_k in set(yk.tolist()))
    Y = c.Y
    ybuf = np.empty((n_steps + 1, Y.size)) if whole_y else rows[:0]
    stop_i = int(yi[list(yk).index(stop_k)]) if whole_y and stop is not None else -1
    if whole_y:
        ybuf[0] = Y
    for k in range(1, n_steps + 1):
        if stopped:
            break
        # communication points from the index, so rounding does not accumulate
        t_next = t1 if k == n_steps else t0 + k * h
        step(t_next - c.t, t_next)
        done = k
        if whole_y:
            ybuf[k] = Y
            stopped = stop is not None and rec.clock.reached(t_next, float(Y[stop_i]))
        else:
            stopped = record(k, t_next)
        if k & 255 == 0:
            progress.to(c.t)
    progress.to(c.t)
    if whole_y:
        rows[:done + 1, yk] = ybuf[:done + 1, yi]
    times = t0 + h * np.arange(done + 1, dtype=float)
    if done == n_steps:
        times[-1] = t1
    for j in range(done + 1):
        rec.t.append(float(times[j]))
        rec.rows.append(rows[j])
    if stopped:
        rec.stopped_at = float(times[done])
    return {"macro_steps": done, "step_sizes": np.diff(times)}
