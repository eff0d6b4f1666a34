"""RSL 2.0 resizable arrays in OSL, whose arrays have a fixed length: a resizable local
``T a[]`` becomes ``T a[BOUND]`` and an ``int rsl_len_a`` that holds its RSL length.

- ``arraylength(a)`` is ``rsl_len_a``; ``resize(a, n)`` sets it to ``n`` clamped to
  [0, BOUND] and zeroes the elements it adds; ``reserve`` does nothing; ``push(a, v)``
  appends while the length is below BOUND (beyond, the value is dropped, as the
  reference evaluator drops it, with its warning W5007); ``pop(a)`` removes and returns
  the last element (0 on an empty array).
- Rejected (E4001): a resizable array that is a function's formal or a shader
  parameter, a resizing call on anything but a resizable local, assigning a whole
  resizable array.

``osl/builtins.py`` names these emitters; the writer calls :func:`declare` for the
declaration of a resizable local.
"""

from __future__ import annotations

from typing import Any

from ..ir import nodes as N
from ..sema.types import RESIZABLE_BOUND as BOUND
from ..sema.types import Type


def length_name(w: Any, var: N.Var) -> str:
    return f"rsl_len_{w.var_name(var)}"


def is_resizable(e: N.Expr) -> bool:
    return e.ty.is_array and e.ty.array == 0


def declare(w: Any, s: N.Declare) -> None:
    """``T a[] = {...};`` -> ``T a[BOUND] = {...}; int rsl_len_a = n;``."""
    name = w.var_name(s.var)
    init = s.init
    items = init.items if isinstance(init, N.ArrayLit) else []
    if init is not None and not isinstance(init, N.ArrayLit):
        w.reject("a resizable array initialised from another array",
                 "initialise it with {...} or push() its elements")
    if len(items) > BOUND:
        w.reject(f"a resizable array of more than {BOUND} elements", f"OSL holds {BOUND}")
        items = items[:BOUND]
    ty = f"{w.type_name(s.var.ty)} {name}[{BOUND}]"
    w.line(f"{ty} = {{{', '.join(w.expr(i) for i in items)}}};" if items else f"{ty};")
    w.line(f"int {length_name(w, s.var)} = {len(items)};  // RSL length (at most {BOUND})")


def _target(w: Any, e: N.Call) -> N.Var | None:
    arg = e.args[0]
    if isinstance(arg, N.Ref) and is_resizable(arg) and arg.var.kind in ("local", "temp"):
        return arg.var
    w.reject(f"{e.name}() of something that is not a resizable local array",
             "declare the array as a local `T a[]`")
    return None


def _helper(w: Any, what: str, elem: Type) -> str:
    t = w.type_name(elem)
    name = f"rsl_{what}_{elem.base}"
    arr = f"output {t} a[{BOUND}], output int n"
    zero = '""' if elem.base == "string" else f"{t}(0)"
    bodies = {
        "push": (f"void {name}({arr}, {t} v)",
                 [f"if (n < {BOUND}) {{ a[n] = v; n += 1; }}"]),
        "pop": (f"{t} {name}({arr})",
                [f"if (n <= 0) return {zero};", "n -= 1;", "return a[n];"]),
        "resize": (f"void {name}({arr}, float size)",
                   [f"int m = (int)clamp(floor(size), 0, {BOUND});",
                    f"for (int i = n; i < m; i++) a[i] = {zero};", "n = m;"]),
    }
    head, body = bodies[what]
    w.own_helper(name, "\n".join([head, "{", *("    " + b for b in body), "}"]) + "\n")
    return name


def arraylength(w: Any, e: N.Call) -> tuple[str, int]:
    arg = e.args[0]
    if isinstance(arg, N.Ref) and is_resizable(arg):
        return f"(float){length_name(w, arg.var)}", 8
    return f"arraylength({w.expr(arg)})", 9


def resize(w: Any, e: N.Call) -> tuple[str, int]:
    var = _target(w, e)
    if var is None:
        return "0", 9
    name = _helper(w, "resize", var.ty.element)
    return f"{name}({w.var_name(var)}, {length_name(w, var)}, {w.expr(e.args[1])})", 9


def reserve(w: Any, e: N.Call) -> tuple[str, int]:
    _target(w, e)
    return "0", 9  # capacity is BOUND already


def push(w: Any, e: N.Call) -> tuple[str, int]:
    var = _target(w, e)
    if var is None:
        return "0", 9
    name = _helper(w, "push", var.ty.element)
    return f"{name}({w.var_name(var)}, {length_name(w, var)}, {w.expr(e.args[1])})", 9


def pop(w: Any, e: N.Call) -> tuple[str, int]:
    var = _target(w, e)
    if var is None:
        return "0", 9
    name = _helper(w, "pop", var.ty.element)
    return f"{name}({w.var_name(var)}, {length_name(w, var)})", 9
