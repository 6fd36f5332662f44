"""The call-site memo of the generated code (codegen.memoize_calls) returns exactly what the plain
call would, for repeated, alternating, signed-zero and NaN arguments."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from impactsim.compiler.codegen import memoize_calls

# statements in the form CasADi writes them
FUNCS = """#include <math.h>
void f(const double *x, double *r) {
  double a0, a1, a2;
  a0=x[0];
  a1=x[1];
  a2=sin(a0);
  r[0]=a2;
  a2=cos(a0);
  r[1]=a2;
  a2=exp(a0);
  r[2]=a2;
  a2=tanh(a0);
  r[3]=a2;
  a2=pow(a0,a1);
  r[4]=a2;
  a2=sin(a0);
  r[5]=a2;
}
"""

DRIVER = r"""#include <math.h>
#include <stdio.h>
#include <string.h>
void f(const double *x, double *r);
static int same(double a, double b) { return memcmp(&a, &b, sizeof a) == 0 || (isnan(a) && isnan(b)); }
int main(void) {
  const double xs[][2] = {{0.0, 1.5}, {-0.0, 1.5}, {-0.0, 1.5}, {0.0, 1.5}, {0.0, 2.5}, {0.0, 2.5},
                          {NAN, 1.5}, {NAN, 1.5}, {1.25, 1.5}, {1.25, 1.5}, {-0.0, -1.0},
                          {0.0, -1.0}, {1e300, 0.5}, {-2.0, 3.0}, {-2.0, 3.0}, {0.7, 0.5}};
  int bad = 0;
  for (size_t k = 0; k < sizeof xs / sizeof xs[0]; k++) {
    double r[6], a = xs[k][0], b = xs[k][1];
    double want[6] = {sin(a), cos(a), exp(a), tanh(a), pow(a, b), sin(a)};
    f(xs[k], r);
    for (int i = 0; i < 6; i++)
      if (!same(r[i], want[i])) { printf("case %zu result %d: %a != %a\n", k, i, r[i], want[i]); bad = 1; }
  }
  return bad;
}
"""


def test_memo_rewrites_every_call_site() -> None:
    text = memoize_calls(FUNCS)
    for name in ("sin", "cos", "exp", "tanh"):
        assert f"={name}(" not in text
    assert text.count("=imp_sin(") == 2 and "=imp_pow(4, a0,a1);" in text


@pytest.mark.parametrize("std", ["c99", "c11"])
def test_memoized_calls_are_the_plain_calls_bit_for_bit(tmp_path: Path, std: str) -> None:
    (tmp_path / "funcs.c").write_text(memoize_calls(FUNCS))
    (tmp_path / "main.c").write_text(DRIVER)
    exe = tmp_path / "memo"
    subprocess.run(["gcc", "-O2", f"-std={std}", "-Wall", "-Werror", "-o", str(exe),
                    str(tmp_path / "funcs.c"), str(tmp_path / "main.c"), "-lm"],
                   check=True, capture_output=True, text=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout
