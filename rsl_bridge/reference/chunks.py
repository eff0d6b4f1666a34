"""A run of the reference evaluator split into chunks of shading points.

numpy's elementwise work over 262,144 points streams every temporary through main
memory (a colour is 6 MiB in float64); over ``Options.chunk`` points at a time (16,384:
384 KiB a colour) the temporaries stay in the cores' caches, and a run is faster for
the same arithmetic (16,384 measured 5-10% faster than 32,768 on the seed shaders at
60,438 and 262,144 points, 2-core Xeon, numpy 1.26). The points are split into equal parts of at most ``Options.chunk``
(none tiny: numpy may pick another loop, so another order of a sum, for a handful of
rows); each is one ``Machine`` over its slice of the inputs and of the varying
parameters; the static analyses are made once and shared.

Contract
- :func:`evaluate_chunked` splits a run of more than twice ``Options.chunk`` points (a
  smaller one gains too little from the caches to pay for a second machine's start) and
  gives the same outputs, bit for bit, as one run over all the points, or None where it
  cannot promise that and the caller must do the one run:
  - only float64 runs without derivative lanes are split (float32 keeps one run: a
    kernel's fast path for a non-negative base, ``builtins_np.pow_``, chooses between two
    float32 formulas by looking at every lane; in float64 the two agree bit for bit);
  - only shaders and lights whose lanes compute from their own values alone
    (``analysis.lane_local``: no textures, ray tracing, resizable arrays, strings that
    could differ between lanes);
  - any diagnostic or error in any chunk (a warning, E5003, E5002, a bad input) gives
    None: the one run then reports exactly what it always did (a warning's text may name
    the first bad value, which a chunk would name for its own points only).
- Masked execution makes every lane's result depend on its own values alone under these
  conditions: a statement runs with a lane active in a chunk exactly when it runs with
  that lane active over all the points, and a uniform branch taken because a chunk's
  lanes agree computes what the masked branch computes on those lanes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..diagnostics import CompileError, Reporter
from ..ir import nodes as N
from ..ir.lights import LightShader
from . import analysis


def evaluate_chunked(machine_cls: type, shader: N.Shader, lights: list[LightShader],
                     inputs: dict[str, Any], n: int, dtype: type, params: dict | None,
                     scene: Any, options: Any) -> tuple[dict, np.ndarray] | None:
    """The outputs and non-finite mask of ``shader`` over ``n`` points, run in chunks of
    ``options.chunk`` points; None where one run over all the points is needed (see the
    module docstring)."""
    size = int(options.chunk)
    if size <= 0 or n <= 2 * size or np.dtype(dtype) != np.float64:
        return None
    if not all(analysis.lane_local(sh) for sh in [shader] + [u.shader for u in lights]):
        return None
    shared: dict = {}
    count = -(-n // size)
    bounds = [n * i // count for i in range(count + 1)]  # equal parts, none tiny
    joined: dict[str, np.ndarray] = {}
    nonfinite = np.zeros(n, bool)
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=False):
        got = _run_chunk(machine_cls, shader, lights, inputs, n, (lo, hi), dtype, params,
                         scene, options, shared)
        if got is None:
            return None
        out, bad = got
        for name, value in out.items():
            if name not in joined:
                joined[name] = np.empty((n,) + value.shape[1:], value.dtype)
            joined[name][lo:hi] = value
        nonfinite[lo:hi] = bad
    return joined, nonfinite


def _run_chunk(machine_cls: type, shader: N.Shader, lights: list[LightShader],
               inputs: dict[str, Any], n: int, span: tuple[int, int], dtype: type,
               params: dict | None, scene: Any, options: Any, shared: dict
               ) -> tuple[dict, np.ndarray] | None:
    """One chunk's outputs and non-finite mask (its machine is gone when this returns);
    None when it reported anything or failed."""
    lo, hi = span
    rep = Reporter()
    m = machine_cls(shader, lights, hi - lo, dtype, scene, rep, options, shared)
    if m.groups > 1:
        return None
    try:
        out = m.run(_slice(inputs, n, lo, hi), _slice(params or {}, n, lo, hi))
    except (CompileError, ValueError, TypeError):
        return None
    finally:
        bad = m.nonfinite
        m.__dict__.clear()  # its dispatch tables of bound methods make a cycle: free now
    return None if rep.items else (out, bad)


def _slice(values: dict[str, Any], n: int, lo: int, hi: int) -> dict[str, Any]:
    return {k: _part(v, n, lo, hi) for k, v in values.items()}


def _part(v: Any, n: int, lo: int, hi: int) -> Any:
    """Points ``lo:hi`` of a per-point value (an array whose first axis is ``n``, or a
    list of them); a uniform value as it is."""
    if isinstance(v, np.ndarray):
        return v[lo:hi] if v.ndim >= 1 and v.shape[0] == n else v
    if isinstance(v, list):
        return [_part(x, n, lo, hi) for x in v]
    return v
