"""The adaptive co-simulation loop in C (cosim_loop.c) over a FlatCoupler: Python sets up the
flat arrays, the raw FMI function pointers and the exchange plan once, then crosses into C
once per chunk of recorded rows (the progress bar moves between chunks). `run_adaptive` in
adaptive.py stays the specification: for the systems this loop covers (`covers`) its results
are bit for bit the same (tests/master/test_cosim_loop.py)."""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any

import numpy as np

from .. import clib
from .adaptive import ALT_MIN, ALT_STEPS, CAP_RELAX, CAP_SHRINK, OnPulse, PulseTrigger
from .fixed_step import Progress
from .flat_coupler import FlatCoupler
from .result import Recorder
from .spec import Settings

_SOURCE = Path(__file__).with_name("cosim_loop.c")
CHUNK = 4096  # recorded rows per call into C

c_long_p = ctypes.POINTER(ctypes.c_long)
c_double_p = ctypes.POINTER(ctypes.c_double)
c_uint_p = ctypes.POINTER(ctypes.c_uint)
c_int_p = ctypes.POINTER(ctypes.c_int)
vp = ctypes.c_void_p


class _Slave(ctypes.Structure):
    _fields_ = [("comp", vp), ("fmi3", ctypes.c_long), ("extrapolate", ctypes.c_long),
                ("set_real", vp), ("get_real", vp), ("do_step", vp), ("set_der", vp),
                ("get_state", vp), ("set_state", vp), ("state", vp),
                ("vr_in", c_uint_p), ("ni", ctypes.c_long), ("vr_out", c_uint_p), ("no", ctypes.c_long),
                ("i0", ctypes.c_long), ("o0", ctypes.c_long),
                ("src", c_long_p), ("dst", c_long_p), ("nlink", ctypes.c_long),
                ("vr_rec", c_uint_p), ("col_rec", c_long_p), ("nrec", ctypes.c_long),
                ("order1", c_int_p)]


class _Ctx(ctypes.Structure):
    _fields_ = [("s", ctypes.POINTER(_Slave)), ("ns", ctypes.c_long),
                ("first", c_long_p), ("first_set", c_long_p), ("nfirst", ctypes.c_long),
                ("late", c_long_p), ("late_reread", c_long_p), ("nlate", ctypes.c_long),
                *[(n, c_double_p) for n in ("U", "Y", "U_prev", "dU", "U_end", "u_scale", "snap_U",
                                            "snap_Y", "snap_Uprev")],
                ("nU", ctypes.c_long), ("nY", ctypes.c_long),
                ("t", ctypes.c_double), ("t_prev", ctypes.c_double), ("have_prev", ctypes.c_long),
                ("order", ctypes.c_long),
                *[(n, ctypes.c_double) for n in ("t1", "atol", "rtol", "h_min", "h_max", "h")],
                ("prediction", ctypes.c_long),
                ("guard", ctypes.c_long), ("alt_steps", ctypes.c_long),
                *[(n, ctypes.c_double) for n in ("alt_min", "cap_shrink", "cap_relax")],
                *[(n, ctypes.c_long) for n in ("g_k", "g_count", "g_caps")],
                ("g_e", ctypes.c_double), ("g_cap", ctypes.c_double),
                ("trig_col", ctypes.c_long), ("trig_armed", ctypes.c_long),
                ("trig_thr", ctypes.c_double),
                ("col_y", c_long_p), ("idx_y", c_long_p), ("ny_rec", ctypes.c_long), ("ncol", ctypes.c_long),
                *[(n, c_double_p) for n in ("rows", "times", "sizes", "errors")],
                ("capacity", ctypes.c_long), ("n", ctypes.c_long),
                ("stop_col", ctypes.c_long), ("stop_op", ctypes.c_long), ("stop_value", ctypes.c_double),
                ("stop_after", ctypes.c_double), ("stop_held", ctypes.c_double),
                ("stop_held_set", ctypes.c_long),
                ("stopped", ctypes.c_long), ("accepted", ctypes.c_long), ("rejected", ctypes.c_long),
                ("fail_slave", ctypes.c_long), ("fail_what", ctypes.c_long),
                ("fail_t", ctypes.c_double), ("fail_h", ctypes.c_double)]


_WHAT = {1: "setting inputs", 2: "reading outputs", 3: "setting input derivatives", 4: "doStep",
         5: "getting the FMU state", 6: "setting the FMU state", 8: "reading recorded variables"}
_OPS = {">=": 0, ">": 1, "<=": 2, "<": 3}


def _loop() -> Any:
    lib = clib.load(_SOURCE)
    if lib is None:
        return None
    fn = lib.cosim_adaptive
    fn.restype = ctypes.c_int
    fn.argtypes = [ctypes.POINTER(_Ctx)]
    return fn


def covers(c: FlatCoupler, st: Settings) -> bool:
    """The systems the C loop runs: Jacobi steps, consistent exchange, the prediction estimate
    (no power bonds: a FlatCoupler has none), gcc available."""
    return (st.compiled and not c.gs and c.consistent and st.error_estimate == "prediction"
            and _loop() is not None)


def _arr(a: np.ndarray, ctype: Any) -> Any:
    return a.ctypes.data_as(ctypes.POINTER(ctype))


class _Setup:
    """The C structures of one run and the numpy arrays they point into (kept alive here)."""

    def __init__(self, c: FlatCoupler, rec: Recorder, t1: float, st: Settings,
                 u_scale0: np.ndarray | None, trigger: PulseTrigger | None) -> None:
        self.keep: list[Any] = []
        self.fm = list(c.steps)
        index = {f.name: j for j, f in enumerate(self.fm)}
        self.slaves = (_Slave * len(self.fm))(*[self._slave(c, f, rec) for f in self.fm])
        self.ncol = len(rec.refs)
        y_rec = [(k, c.offs_o[inst] + i) for k, inst, i in rec._from_y]
        first = [(index[f.name], int(bool(s))) for f, s in c.first]
        late = [(index[f.name], int(bool(r))) for f, r in c.late]
        self.u_scale = np.abs(c.U).copy() if u_scale0 is None else u_scale0.copy()
        self.snaps = [np.zeros_like(c.U), np.zeros_like(c.Y), np.zeros_like(c.U)]
        self.rows = np.empty((CHUNK, max(1, self.ncol)))
        self.times, self.sizes, self.errors = (np.empty(CHUNK) for _ in range(3))
        stop = rec.stop
        ctx = _Ctx(s=self.slaves, ns=len(self.fm), nU=c.U.size, nY=c.Y.size,
                   t=c.t, t_prev=c.t_prev if c.t_prev is not None else 0.0,
                   have_prev=int(c.t_prev is not None), order=c.order, t1=t1, atol=st.atol,
                   rtol=st.rtol, h_min=st.h_min, h_max=st.h_max, h=min(st.step, st.h_max),
                   prediction=1, guard=int(st.stability_guard), alt_steps=ALT_STEPS,
                   alt_min=ALT_MIN, cap_shrink=CAP_SHRINK, cap_relax=CAP_RELAX, g_k=-1,
                   g_count=0, g_caps=0, g_e=0.0, g_cap=float("inf"),
                   trig_col=trigger.column if trigger else -1,
                   trig_armed=int(trigger.armed) if trigger else 0,
                   trig_thr=trigger.threshold if trigger else 0.0, ncol=self.ncol, capacity=CHUNK,
                   stop_col=rec.refs.index(stop.signal) if stop is not None else -1,
                   stop_op=_OPS[stop.op] if stop is not None else -1,
                   stop_value=stop.value if stop is not None else 0.0,
                   stop_after=stop.after if stop is not None else 0.0,
                   stop_held=rec.clock.held_at if rec.clock.held_at is not None else 0.0,
                   stop_held_set=int(rec.clock.held_at is not None))
        ctx.first, ctx.first_set = self._longs([j for j, _ in first], [s for _, s in first])
        ctx.late, ctx.late_reread = self._longs([j for j, _ in late], [r for _, r in late])
        ctx.nfirst, ctx.nlate = len(first), len(late)
        ctx.col_y, ctx.idx_y = self._longs([k for k, _ in y_rec], [i for _, i in y_rec])
        ctx.ny_rec = len(y_rec)
        for name, a in (("U", c.U), ("Y", c.Y), ("U_prev", c.U_prev), ("dU", c.dU), ("U_end", c.U_end),
                        ("u_scale", self.u_scale), ("snap_U", self.snaps[0]), ("snap_Y", self.snaps[1]),
                        ("snap_Uprev", self.snaps[2]), ("rows", self.rows), ("times", self.times),
                        ("sizes", self.sizes), ("errors", self.errors)):
            setattr(ctx, name, _arr(a, ctypes.c_double))
        self.ctx = ctx

    def _longs(self, *lists: list[int]) -> list[Any]:
        out = []
        for values in lists:
            a = np.array(values or [0], dtype=np.int_)
            self.keep.append(a)
            out.append(_arr(a, ctypes.c_long))
        return out

    def _uints(self, values: Any) -> Any:
        a = np.array(list(values) or [0], dtype=np.uintc)
        self.keep.append(a)
        return _arr(a, ctypes.c_uint)

    def _slave(self, c: FlatCoupler, f: Any, rec: Recorder) -> _Slave:
        s = f.slave
        fn = s.fmu._functions
        names = (("fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep", None, "fmi3GetFMUState",
                  "fmi3SetFMUState") if s.fmi3 else
                 ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep", "fmi2SetRealInputDerivatives",
                  "fmi2GetFMUstate", "fmi2SetFMUstate"))
        ptr = [ctypes.cast(fn[n], vp).value if n else None for n in names]
        ks, vrs = rec._from_fmu.get(f.name, ([], []))
        order1 = np.ones(max(1, f.i1 - f.i0), dtype=np.intc)
        self.keep.append(order1)
        state = s.get_fmu_state()  # allocated here, updated in place by every save in C
        self.keep.append(state)
        src, dst = self._longs(list(f.src), list(f.dst))
        col_rec, = self._longs(list(ks))
        return _Slave(comp=s.fmu.component, fmi3=int(s.fmi3), extrapolate=int(f.set_du is not None),
                      set_real=ptr[0], get_real=ptr[1], do_step=ptr[2], set_der=ptr[3],
                      get_state=ptr[4], set_state=ptr[5], state=state.value if hasattr(state, "value")
                      else state, vr_in=self._uints(s._in.vr[: s._in.n]), ni=f.i1 - f.i0,
                      vr_out=self._uints(s._out.vr[: s._out.n]), no=f.o1 - f.o0, i0=f.i0, o0=f.o0,
                      src=src, dst=dst, nlink=len(f.src), vr_rec=self._uints(vrs), col_rec=col_rec,
                      nrec=len(vrs), order1=_arr(order1, ctypes.c_int))

    def free(self) -> None:
        for f, s in zip(self.fm, self.slaves, strict=True):
            f.slave.free_fmu_state(ctypes.c_void_p(s.state))


def run_adaptive_compiled(c: FlatCoupler, rec: Recorder, t1: float, st: Settings,
                          progress: Progress, u_scale0: np.ndarray | None = None,
                          trigger: PulseTrigger | None = None,
                          on_pulse: OnPulse | None = None) -> dict[str, Any]:
    """run_adaptive(c, rec, t1, st, flat_step, progress, ...) with the loop in C."""
    fn = _loop()
    stop = rec.sample(c.t, c.y)
    setup = _Setup(c, rec, t1, st, u_scale0, trigger)
    ctx = setup.ctx
    ctx.stopped = int(stop)
    sizes: list[np.ndarray] = []
    errors: list[np.ndarray] = []
    try:
        while True:
            ctx.n = 0
            rc = fn(ctypes.byref(ctx))
            n = ctx.n
            rec.t.extend(setup.times[:n].tolist())
            rec.rows.extend(setup.rows[:n].copy())
            sizes.append(setup.sizes[:n].copy())
            errors.append(setup.errors[:n].copy())
            c.t, c.t_prev = ctx.t, (ctx.t_prev if ctx.have_prev else None)
            progress.to(c.t)
            if rc < 0:
                raise _failure(c, setup, ctx)
            if rc == 2 and on_pulse is not None:
                on_pulse(c.t, setup.u_scale)
            if rc == 0:
                break
    finally:
        setup.free()
    for f in c.fm.values():
        f.slave.time = c.t
    if ctx.stopped:
        rec.stopped_at = rec.t[-1]
    return {"macro_steps": int(ctx.accepted), "rejected_steps": int(ctx.rejected),
            "step_sizes": np.concatenate(sizes), "error_estimates": np.concatenate(errors),
            "stability_caps": int(ctx.g_caps), "energy_residual": {}}


def _failure(c: FlatCoupler, setup: _Setup, ctx: _Ctx) -> Exception:
    if ctx.fail_what == 7:  # non-finite outputs: the Python check names the variable
        try:
            c.check_y(ctx.fail_t)
        except Exception as e:  # noqa: BLE001 - the located error of the check
            return e
    f = setup.fm[ctx.fail_slave] if ctx.fail_slave >= 0 else setup.fm[0]
    what = _WHAT.get(ctx.fail_what, "a non-finite output")
    if ctx.fail_what == 4:
        what = f"doStep(t={ctx.fail_t:.9g}, h={ctx.fail_h:.3g})"
    return c.fail(f, what, ctx.fail_t)
