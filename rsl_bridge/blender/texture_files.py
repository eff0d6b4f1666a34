"""The image files an RSL node's shader reads: listed, loaded as Blender images, packed and
relinked (bpy).

Contract
--------
- At import and reload (importer._apply) :func:`record` stores the translation's texture
  files (``Translation.textures``: each name as written, the file found, the parameter
  that passes it) in the node's state, and :func:`load_images` makes a Blender image for
  each file found (``bpy.data.images``, the same entry for the same file, with a fake user
  so that it is saved, and packed, with the .blend) and logs a warning for each one that
  is missing. A missing constant name never gets here: it is error E4007 and the import
  stops; a missing one is a parameter's default (its socket may name a file later).
- :func:`texture_rows` is what the panel shows: per texture the file the render reads
  (for a parameter, its socket's current value: Cycles opens that string as it is), found
  or missing, the Blender image and whether it is packed.
- :func:`pack` packs a texture's image into the .blend. When the file is gone later
  (the .blend was moved to another machine), :func:`texture_map` writes the packed bytes
  to a file in the system's temporary folder (named by their hash) and the translation
  uses that file instead (Cycles' OSL texture() reads files, not Blender images); after a
  .blend is loaded, :func:`restore_packed` (handlers.py) re-translates the nodes whose
  texture file is gone so, without a button press.
- :func:`relink` points a texture at another file: the node's relinks (name as written ->
  file, ``Options.texture_map``) gain the entry and the node is re-translated; a
  parameter's socket is set to the new file too.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import bpy

from .shader_node import NodeState

#: the custom property that marks a Blender image made for a texture (its name as written)
IMAGE_KEY = "rsl_bridge_texture"


@dataclass
class TextureRow:
    name: str  # as written in the shader: the key of the node's relinks
    param: str  # the shader parameter that passes it ("" for a constant name)
    path: str  # the file the render reads (the name as given when it is not found)
    found: bool
    linked: bool = False  # the parameter's socket is linked: its value comes from a node
    image: str = ""  # the Blender image ("" when there is none)
    packed: bool = False
    relinked: bool = False


def record(node: bpy.types.Node, textures: list[Any]) -> None:
    """Store a translation's texture files (texfiles.TextureUse) on the node."""
    state = NodeState.read(node)
    images = {entry[0]: entry[4] for entry in state.textures if len(entry) > 4}
    state.textures = [[u.name, u.path or "", u.param or "", u.call, images.get(u.name, "")]
                      for u in textures]
    state.write(node)


def _socket(node: bpy.types.Node, param: str) -> bpy.types.NodeSocket | None:
    from ..osl.names import safe

    return node.inputs.get(safe(param)) if param else None


def _image_for(path: str, name: str) -> bpy.types.Image:
    image = bpy.data.images.load(path, check_existing=True)
    image.use_fake_user = True  # no material uses it: without a user it is not saved
    image[IMAGE_KEY] = name
    return image


def load_images(node: bpy.types.Node, log: Any) -> None:
    """A Blender image per texture file found; a warning per missing one."""
    state = NodeState.read(node)
    for entry in state.textures:
        name, path, param = entry[0], entry[1], entry[2]
        packed = bpy.data.images.get(entry[4]) if len(entry) > 4 and entry[4] else None
        if packed is not None and packed.packed_file is not None:
            continue  # a packed image stands for its texture until it is relinked
        if path:
            try:
                image = _image_for(path, name)
            except RuntimeError as exc:  # Blender cannot read it (Cycles may still)
                log.warning(f"texture '{name}': no Blender image for {path} ({exc})")
                continue
            entry[4:] = [image.name]
            continue
        where = str(Path(name) if os.path.isabs(name) else Path.cwd() / name)
        log.warning(f"texture '{name}' (parameter '{param}') is missing: {where} does not "
                    "exist, so the render shows magenta there; set the parameter or use "
                    "Relink in the RSL panel's Textures")
    state.write(node)


def texture_rows(node: bpy.types.Node) -> list[TextureRow]:
    """What the panel shows of the node's texture files (see the module docstring)."""
    state = NodeState.read(node)
    rows = []
    for entry in state.textures:
        name, path, param = entry[0], entry[1], entry[2]
        image = bpy.data.images.get(entry[4]) if len(entry) > 4 and entry[4] else None
        socket = _socket(node, param)
        linked = socket is not None and socket.is_linked
        if socket is not None and not linked:
            path = str(socket.default_value)
        shown = path or name
        rows.append(TextureRow(name, param, shown, bool(path) and Path(shown).is_file(), linked,
                               image.name if image is not None else "",
                               image is not None and image.packed_file is not None,
                               name in state.texture_map))
    return rows


def _node_state_entry(node: bpy.types.Node, index: int) -> list[str]:
    textures = NodeState.read(node).textures
    if not 0 <= index < len(textures):
        raise IndexError(f"the node has no texture {index} (it has {len(textures)})")
    return textures[index]


def pack(node: bpy.types.Node, index: int) -> str:
    """Pack texture ``index``'s image into the .blend; returns the image's name."""
    entry = _node_state_entry(node, index)
    image = bpy.data.images.get(entry[4]) if len(entry) > 4 and entry[4] else None
    if image is None:
        raise ValueError(f"texture '{entry[0]}' has no Blender image: its file is missing "
                         "(Relink it first)")
    if image.packed_file is None:
        image.pack()
    return image.name


def _image(entry: list[str]) -> bpy.types.Image | None:
    return bpy.data.images.get(entry[4]) if len(entry) > 4 and entry[4] else None


def _unpacked(image: bpy.types.Image) -> str:
    """The packed bytes of ``image`` as a file in the system's temporary folder, named by
    their hash (the same bytes: the same file, in every session on this machine)."""
    data = image.packed_file.data
    folder = Path(tempfile.gettempdir()) / "rsl_bridge_textures"
    folder.mkdir(parents=True, exist_ok=True)
    suffix = Path(bpy.path.abspath(image.filepath)).suffix or ".tx"
    stem = bpy.path.clean_name(Path(image.name).stem)
    target = folder / f"{hashlib.sha1(data).hexdigest()[:16]}_{stem}{suffix}"
    if not target.is_file() or target.stat().st_size != len(data):
        tmp = target.with_suffix(target.suffix + ".part")
        tmp.write_bytes(data)
        os.replace(tmp, target)
    return str(target)


def texture_map(node: bpy.types.Node | None) -> dict[str, str]:
    """The node's relinks, plus each packed texture whose file is gone (see the module
    docstring), for ``Options.texture_map``."""
    if node is None:
        return {}
    state = NodeState.read(node)
    out = dict(state.texture_map)
    for entry in state.textures:
        image = _image(entry)
        if image is None or image.packed_file is None:
            continue
        target = out.get(entry[0]) or bpy.path.abspath(image.filepath)
        if target and Path(target).is_file():
            continue
        out[entry[0]] = _unpacked(image)
    return out


def relink(context: bpy.types.Context, material: bpy.types.Material, node: bpy.types.Node,
           index: int, path: str, search: Any, log: Any) -> bpy.types.Node | None:
    """Point texture ``index`` at ``path`` and re-translate the node (module docstring)."""
    from .importer import reload_node

    entry = _node_state_entry(node, index)
    new = bpy.path.abspath(path)
    if not Path(new).is_file():
        log.error(f"cannot relink texture '{entry[0]}': {new} is not a file")
        return None
    state = NodeState.read(node)
    old = dict(state.texture_map), [list(e) for e in state.textures]
    state.texture_map[entry[0]] = new
    state.textures[index][4:] = [""]  # the new file gets its own image
    state.write(node)
    done = reload_node(context, material, node, search, log)
    if done is None:
        state = NodeState.read(node)
        state.texture_map, state.textures = old
        state.write(node)
        return None
    socket = _socket(done, entry[2])
    if socket is not None and not socket.is_linked:
        socket.default_value = str(Path(new).resolve())
    log.info(f"texture '{entry[0]}' relinked to {new}")
    return done


def restore_packed(context: bpy.types.Context, search: Any, log: Any) -> int:
    """After a .blend is loaded: re-translate each RSL node that reads a packed texture
    whose file (the one its translation used) is gone, so the render reads the packed
    bytes (module docstring). Returns how many nodes were re-translated."""
    from .importer import all_rsl_nodes, reload_node

    done = 0
    for material, node in all_rsl_nodes():
        stale = any(_image(e) is not None and _image(e).packed_file is not None
                    and not (e[1] and Path(e[1]).is_file())
                    for e in NodeState.read(node).textures)
        if stale and reload_node(context, material, node, search, log) is not None:
            done += 1
    return done
