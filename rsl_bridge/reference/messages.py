"""The reference evaluator's ``attribute()``, ``option()`` and ``rendererinfo()``
(``reference/builtins_np.py`` registers the kernel): the answers of
``rsl_bridge/messages.py`` from the scene the evaluator knows (``spaces.SceneInfo``: its
image size, clipping planes and shaded object's name). A query that table does not
answer for the output's type returns 0 and leaves the output alone, as in Cycles; an
``identifier:name`` the scene does not give ("") also returns 0.
"""

from __future__ import annotations

from typing import Any

from .. import messages as M


def limit(e: Any) -> str | None:
    """Forms the kernel cannot run: a name computed at run time, a resizable array."""
    from ..ir import nodes as N

    if not isinstance(e.args[0], N.Const):
        return f"{e.name}() with a name computed at run time"
    ty = e.args[1].ty
    if ty.is_array and ty.array == 0:
        return f"{e.name}() into a resizable array"
    return None


def query(m: Any, e: Any, a: list) -> float:
    """The kernel: store the answer in ``e.args[1]`` and return 1, else return 0."""
    name, out = e.args[0].value, e.args[1]
    ty = out.ty
    length = ty.array if ty.is_array else 0
    base = ty.element.base if ty.is_array else ty.base
    if M.answer(e.name, name, base, length) is None:
        return 0.0
    value = _value(m.spaces, e.name, name)
    if value is None:
        return 0.0
    if isinstance(value, tuple):
        old = list(a[1])
        k = min(len(value), length)
        value = [float(x) for x in value[:k]] + old[k:]
    m.store(out, value)
    return 1.0


def _value(scene: Any, function: str, name: str) -> Any:
    key = (function, name)
    w, h = float(scene.width), float(scene.height)
    values: dict[tuple[str, str], Any] = {
        ("attribute", "identifier:name"): scene.object_name or None,
        ("attribute", "Sides"): 2.0,
        ("option", "Format"): (w, h, 1.0),
        ("option", "FrameAspectRatio"): w / h if h else 1.0,
        ("option", "Clipping"): tuple(float(c) for c in scene.clip),
        ("rendererinfo", "renderer"): M.RENDERER,
        ("rendererinfo", "version"): tuple(float(x) for x in M.VERSION),
        ("rendererinfo", "versionstring"): M.VERSION_STRING,
    }
    return values[key]


def surface(m: Any, e: Any, a: list) -> float:
    """``surface("name", v)`` in a light shader: the running surface's parameter (the
    rule of ``osl/messages.py``: the same type, or a float parameter for a triple v);
    0 outside a light, for another kind of shader or a parameter it lacks."""
    out = e.args[1]
    sh = m.sh
    if not m.in_light or sh.kind != "surface" or not isinstance(a[0], str):
        return 0.0
    want = out.ty
    for p in sh.params:
        pty = p.var.ty
        if p.var.name == a[0] and (pty == want or (pty.is_float and want.is_triple)):
            value = m.shader_frame.locals[id(p.var)]
            m.store(out, m.tri(value) if pty != want else value)
            return 1.0
    return 0.0


def surface_limit(e: Any) -> str | None:
    from ..ir import nodes as N

    if not isinstance(e.args[0], N.Const):
        return "surface() with a name computed at run time"
    return None
