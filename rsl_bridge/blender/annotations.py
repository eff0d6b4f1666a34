"""Parameter hints that shaders carry for their user interface (no bpy).

RenderMan shader libraries annotate parameters with pragmas that RSL compilers ignore:

    #pragma annotation Kd "gadgettype=floatslider;min=0;max=1;label=Diffuse;page=Basic"

(the parameter name may be quoted; ``key=value`` pairs separated by ``;``). The add-on
reads ``min``, ``max``, ``label``, ``hint`` (or ``help``) and ``page`` (a group in the
sidebar) from the shader's own file; other keys are kept but unused, and files it
``#include``s are not read. The preprocessor still reports each such pragma as ignored
(W1001): the translation does not depend on them.
"""

from __future__ import annotations

import re

_ANNOTATION = re.compile(r'^[ \t]*#[ \t]*pragma[ \t]+annotation[ \t]+"?(\w+)"?[ \t]+"([^"\n]*)"',
                         re.MULTILINE)


def parse_annotations(text: str) -> dict[str, dict[str, str]]:
    """Parameter name -> {key: value} from the ``#pragma annotation`` lines of ``text``
    (later lines add to, and override, earlier ones)."""
    out: dict[str, dict[str, str]] = {}
    for name, body in _ANNOTATION.findall(text or ""):
        entry = out.setdefault(name, {})
        for item in body.split(";"):
            key, sep, value = item.partition("=")
            if sep and key.strip():
                entry[key.strip().lower()] = value.strip()
    return out


def value_range(hints: dict[str, str]) -> tuple[float | None, float | None]:
    """(min, max) from a parameter's hints; None where absent or not a number."""
    def number(key: str) -> float | None:
        try:
            return float(hints[key])
        except (KeyError, ValueError):
            return None

    return number("min"), number("max")
