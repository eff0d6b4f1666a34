"""A shader's bodies walked once per write: what the OSL back end's scans share.

Input: an IR shader. Output (:class:`Bodies`): for its body, then each function's (in
``shader.functions`` order), ``ir.walk.walk_stmts``' statements and the set of their
classes. The lighting plan (``assemble.plan_lighting``), the light cache
(``lightloop``), the shadowing renames and the return tests (``writer``) read these
instead of walking the bodies again; a class missing from a body's set skips a scan.
The IR does not change while a shader is written.
"""

from __future__ import annotations

from ..ir import nodes as N
from ..ir.walk import walk_stmts


class Bodies:
    """The shader's body, then each function's: ``stmts[i]``, ``walk_stmts``' statements
    of body i, and ``kinds[i]``, their classes. The one walk that the lighting plan, the
    light cache, the renames and the return test of one write share (the IR does not
    change while it is written); the classes let each skip a scan that finds nothing."""

    __slots__ = ("stmts", "kinds", "all")

    def __init__(self, sh: N.Shader) -> None:
        self.stmts = [list(walk_stmts(body))
                      for body in [sh.body, *(fn.body for fn in sh.functions)]]
        self.kinds = [set(map(type, stmts)) for stmts in self.stmts]
        self.all = set().union(*self.kinds)

    def has(self, cls: type, i: int | None = None) -> bool:
        """Whether body ``i`` (None: any body) holds a statement that is a ``cls``."""
        kinds = self.all if i is None else self.kinds[i]
        if cls in kinds:
            return True
        return bool(cls.__subclasses__()) and any(issubclass(k, cls) for k in kinds)

    def of(self, cls: type) -> list:
        """The statements that are a ``cls``, of every body, in walk order."""
        if not self.has(cls):
            return []
        return [st for stmts in self.stmts for st in stmts if isinstance(st, cls)]


def body_statements(sh: N.Shader) -> Bodies:
    """:class:`Bodies` of ``sh``: its bodies walked once."""
    return Bodies(sh)
