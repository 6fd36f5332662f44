"""Code generation: the ODE's CasADi functions as C, plus the glue of `runtime/model.h`.

CasADi's `CodeGenerator` writes the numerics (`model_funcs.c`); `model_glue.c` adapts CasADi's
calling convention (argument/result pointer arrays and work vectors) to the plain functions the
runtime calls, with work vectors on the stack so instances in different threads share nothing.
"""

from __future__ import annotations

import hashlib
import re
import tempfile
from pathlib import Path

import casadi as ca

from .compiled_model import CompiledModel, Variable
from .ode import Ode


def _c_double(v: float) -> str:
    return repr(float(v)) if v == v and abs(v) != float("inf") else "0.0"


def _c_array(name: str, ctype: str, values: list[str]) -> str:
    body = ", ".join(values) if values else "0"
    return f"static const {ctype} {name}[] = {{{body}}};\n"


def identifier_for(name: str) -> str:
    return re.sub(r"\W", "_", name)


def _call(fname: str, f: ca.Function, args: list[str], results: list[str]) -> str:
    """C body calling a CasADi-generated function with stack work vectors."""
    n_arg, n_res = f.sz_arg(), f.sz_res()
    n_iw, n_w = f.sz_iw(), f.sz_w()
    arg_init = ", ".join(args + ["0"] * (n_arg - len(args)))
    res_init = ", ".join(results + ["0"] * (n_res - len(results)))
    return (
        f"    const casadi_real *arg[{max(n_arg, 1)}] = {{{arg_init}}};\n"
        f"    casadi_real *res[{max(n_res, 1)}] = {{{res_init}}};\n"
        f"    casadi_int iwork[{max(n_iw, 1)}];\n"
        f"    casadi_real work[{max(n_w, 1)}];\n"
        f"    return {fname}(arg, res, iwork, work, 0) != 0;\n"
    )


# Every call site of these functions remembers its last argument and result. Many arguments
# stay the same over thousands of evaluations: the per-pass scatter terms (sin, exp of constants
# of a hammer pass) and the contact laws' powers while a contact is open (pow(0, n)). A hit
# returns the very value the call would, so results are bit for bit those without the memo;
# arguments are compared as bit patterns (sin(-0.0) is -0.0 while -0.0 == 0.0; a NaN argument
# returns the NaN the call gave).
UNARY = ("sin", "cos", "exp", "tanh")
MEMOIZED = (*UNARY, "pow")
_CALL = re.compile(r"(?<![\w.])(" + "|".join(MEMOIZED) + r")\(")
_MEMO_PRELUDE = """
/* impactsim: call-site memo of transcendental functions (compiler/codegen.py, MEMOIZED) */
#include <string.h>
#if defined(__GNUC__)
#define IMP_THREAD __thread
#elif defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L
#define IMP_THREAD _Thread_local
#endif
#ifdef IMP_THREAD
typedef struct { unsigned long long a, b; double v; int ok; } imp_memo_t;
/* one memo per thread: instances in different threads share nothing */
static IMP_THREAD imp_memo_t imp_memo[%(n)d];
static inline unsigned long long imp_bits(double x) {
  unsigned long long k; memcpy(&k, &x, sizeof k); return k; }
#define IMP_MEMO1(f) \\
  static inline double imp_##f(int i, double x) { \\
    imp_memo_t *c = &imp_memo[i]; unsigned long long k = imp_bits(x); \\
    if (c->ok && c->a == k) return c->v; \\
    c->a = k; c->ok = 1; return c->v = f(x); }
%(unary)s
static inline double imp_pow(int i, double x, double y) {
  imp_memo_t *c = &imp_memo[i]; unsigned long long k = imp_bits(x), l = imp_bits(y);
  if (c->ok && c->a == k && c->b == l) return c->v;
  c->a = k; c->b = l; c->ok = 1; return c->v = pow(x, y); }
#else
%(plain)s
#define imp_pow(i, x, y) pow(x, y)
#endif
"""


def memoize_calls(c_text: str) -> str:
    """Route each call of a MEMOIZED function in CasADi's statements through its own memo."""
    sites = 0

    def site(m: re.Match[str]) -> str:
        nonlocal sites
        sites += 1
        return f"imp_{m.group(1)}({sites - 1}, "

    lines = [(_CALL.sub(site, ln) if re.match(r"\s+a\d+=", ln) else ln)
             for ln in c_text.splitlines(keepends=True)]
    if not sites:
        return c_text
    head = "#include <math.h>\n"
    text = "".join(lines)
    if head not in text:
        raise ValueError("CasADi's generated code no longer includes <math.h> where expected")
    prelude = _MEMO_PRELUDE % {"n": sites, "unary": " ".join(f"IMP_MEMO1({f})" for f in UNARY),
                               "plain": "\n".join(f"#define imp_{f}(i, x) {f}(x)" for f in UNARY)}
    return text.replace(head, head + prelude, 1)


def generate_c(ode: Ode, identifier: str, token: str) -> dict[str, str]:
    """Return {file name: C text} for model_funcs.c/.h and model_glue.c."""
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator("model_funcs.c", {"with_header": True, "casadi_int": "int"})
        for f in (ode.eval, ode.deriv, ode.jvp, ode.jac, ode.calc_params, ode.start):
            cg.add(f)
        cg.generate(tmp + "/")
        sources = {n: (Path(tmp) / n).read_text() for n in ("model_funcs.c", "model_funcs.h")}
    sources["model_funcs.c"] = memoize_calls(sources["model_funcs.c"])
    dae = ode.dae
    nominals = []
    for n in ode.states:
        nom = dae.info[n].nominal if n in dae.info else None
        nominals.append(_c_double(abs(nom)) if isinstance(nom, (int, float)) and nom else "1.0")
    p_types = {"Real": "0", "Integer": "1", "Boolean": "2"}
    u_start = []
    for v in dae.inputs:
        s = ca.SX(v.start) if v.start is not None else ca.SX(0)
        u_start.append(_c_double(float(ca.DM(s))) if s.is_constant() else "0.0")
    glue = [
        "/* generated by impactsim.compiler.codegen: the model contract of runtime/model.h */\n",
        '#include "model.h"\n#include "model_funcs.h"\n\n',
        _c_array("x_nominal", "double", nominals),
        _c_array("u_start", "double", u_start),
        _c_array("p_default", "double", [_c_double(q.default or 0.0) for q in dae.tunable]),
        _c_array("p_type", "int", [p_types[q.info.type] for q in dae.tunable]),
        _c_array("z_kind", "int", [str(r.kind) for r in dae.relations.items]),
        "\nconst ModelInfo MODEL_INFO = {\n",
        f'    "{identifier}", "{token}",\n',
        f"    {len(ode.states)}, {len(dae.inputs)}, {len(ode.outputs)}, {len(dae.tunable)}, "
        f"{len(dae.calculated)}, {len(ode.locals)}, {len(dae.relations.items)},\n",
        "    x_nominal, u_start, p_default, p_type, z_kind\n};\n\n",
        "int model_calc_params(const double *p, double *pc) {\n",
        _call("mdl_calc_params", ode.calc_params, ["p"], ["pc"]), "}\n\n",
        "int model_start(double t0, const double *p, const double *pc, double *x0) {\n",
        _call("mdl_start", ode.start, ["&t0", "p", "pc"], ["x0"]), "}\n\n",
        "int model_eval(double t, const double *x, const double *u, const double *p,\n"
        "               const double *pc, const double *m, double *xdot, double *y, double *z,\n"
        "               double *w) {\n",
        _call("mdl_eval", ode.eval, ["&t", "x", "u", "p", "pc", "m"], ["xdot", "y", "z", "w"]),
        "}\n\n",
        "int model_deriv(double t, const double *x, const double *u, const double *p,\n"
        "                const double *pc, const double *m, double *xdot, double *z) {\n",
        _call("mdl_deriv", ode.deriv, ["&t", "x", "u", "p", "pc", "m"], ["xdot", "z"]),
        "}\n\n",
        "int model_jvp(double t, const double *x, const double *u, const double *p,\n"
        "              const double *pc, const double *m, const double *dx, const double *du,\n"
        "              double *dxdot, double *dy) {\n",
        _call("mdl_jvp", ode.jvp, ["&t", "x", "u", "p", "pc", "m", "dx", "du"],
              ["dxdot", "dy"]),
        "}\n\n",
        "int model_jac(double t, const double *x, const double *u, const double *p,\n"
        "              const double *pc, const double *m, double *fx, double *ft) {\n",
        _call("mdl_jac", ode.jac, ["&t", "x", "u", "p", "pc", "m"], ["fx", "ft"]),
        "}\n",
    ]
    sources["model_glue.c"] = "".join(glue)
    return sources


def _der_unit(unit: str | None) -> str | None:
    if not unit:
        return None
    if unit.endswith("/s"):
        return unit + "2"
    return unit + "/s"


def _num(node: object) -> float | None:
    return float(node) if isinstance(node, (int, float)) and not isinstance(node, bool) else None


def compile_model(ode: Ode, identifier: str | None = None) -> CompiledModel:
    """Assign value references (layout of runtime/README.md) and generate the C sources."""
    dae = ode.dae
    identifier = identifier or identifier_for(dae.name)
    variables: list[Variable] = []
    vr = 1

    def add(name: str, kind: str, info: object = None, **kw: object) -> Variable:
        nonlocal vr
        attrs = {}
        if info is not None:
            attrs = dict(unit=getattr(info, "unit", None),
                         description=getattr(info, "description", "") or "",
                         min=_num(getattr(info, "min", None)), max=_num(getattr(info, "max", None)),
                         nominal=_num(getattr(info, "nominal", None)))
        attrs.update(kw)  # type: ignore[arg-type]
        v = Variable(name=name, kind=kind, vr=vr, **attrs)  # type: ignore[arg-type]
        variables.append(v)
        vr += 1
        return v

    start_f = ode.start
    p0 = [q.default for q in dae.tunable]
    pc0 = ode.calc_params(p0) if dae.tunable else ca.DM.zeros(len(dae.calculated))
    x0 = [float(v) for v in ca.DM(start_f(0.0, p0, pc0)).full().ravel()] if ode.states else []
    state_vars = []
    for n, s0 in zip(ode.states, x0):
        info = dae.info.get(n)
        fixed = bool(info.fixed) if info is not None and info.fixed is not None else True
        state_vars.append(add(n, "state", info, start=s0, fixed=fixed))
    for n, sv in zip(ode.states, state_vars):
        info = dae.info.get(n)
        add(f"der({n})", "derivative", None, unit=_der_unit(info.unit if info else None),
            derivative_of=sv.vr, description=f"derivative of {n}")
    for v in dae.inputs:
        s = ca.SX(v.start) if v.start is not None else ca.SX(0)
        add(v.name, "input", v.info, start=float(ca.DM(s)) if s.is_constant() else 0.0)
    for n in ode.outputs:
        add(n, "output", dae.info[n])
    for q in dae.tunable:
        add(q.name, "parameter", q.info, start=q.default, type=q.info.type)
    for q, val in zip(dae.calculated, ca.DM(pc0).full().ravel() if dae.calculated else []):
        add(q.name, "calculatedParameter", q.info, type=q.info.type, start=float(val))
    for n in ode.locals:
        add(n, "local", dae.info.get(n))

    structure = "|".join(f"{v.name}:{v.kind}:{v.type}" for v in variables)
    token = "{" + str(_uuid_from(structure + identifier)) + "}"
    n_x = len(ode.states)
    known_vrs = [v.vr for v in state_vars] + [v.vr for v in variables if v.kind == "input"]
    unknown_vrs = [v.vr for v in variables if v.kind == "derivative"] + \
        [v.vr for v in variables if v.kind == "output"]
    dependencies = {vr_: [known_vrs[c] for c in cols]
                    for vr_, cols in zip(unknown_vrs, ode.dependencies)}
    return CompiledModel(
        identifier=identifier,
        modelica_name=dae.name,
        description=dae.description,
        token=token,
        variables=variables,
        nx=n_x, nu=len(dae.inputs), ny=len(ode.outputs), np=len(dae.tunable),
        npc=len(dae.calculated), nw=len(ode.locals), nz=len(dae.relations.items),
        dependencies=dependencies,
        c_sources=generate_c(ode, identifier, token),
    )


def _uuid_from(text: str) -> str:
    h = hashlib.sha256(text.encode()).hexdigest()
    return f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}"
