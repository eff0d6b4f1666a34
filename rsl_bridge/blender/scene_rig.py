"""Read a .blend's lights as a light rig in a child bpy process (for the batch engine,
which never imports bpy): ``python -m rsl_bridge.blender.scene_rig FILE.blend MODE OUT.json``.

OUT.json: ``{"ok": true, "toml": RIG TOML | null}`` (null: the file has no light object
that renders) or ``{"ok": false, "error": message}``; exit 0, 1 on failure, 2 for usage.
The rig is rsl_bridge.blender.lights.rig_from_scene's at the file's current frame (its
layout: the lights' names, shaders, categories; the worker sets the values per frame).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print("usage: python -m rsl_bridge.blender.scene_rig FILE.blend MODE OUT.json",
              file=sys.stderr)
        return 2
    blend, mode, out = argv
    from .serve import die_with_parent

    die_with_parent()
    try:
        from .lights import scene_rig_toml
        from .render import setup_osl_path

        setup_osl_path()
        result = {"ok": True, "toml": scene_rig_toml(str(Path(blend).resolve()), mode)}
    except Exception as exc:  # reported to the batch as the task's failure
        result = {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
    Path(out).write_text(json.dumps(result), encoding="utf-8")
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
