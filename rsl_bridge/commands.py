"""``rsl-bridge <command> ...``: the tools beyond translation.

Each command lives in its own module, which provides ``add_arguments(parser)`` and
``run(args) -> int``; this module only dispatches, so ``rsl-bridge --help`` lists them
without importing bpy or numpy-heavy code. Exit codes follow rsl2osl: 0 success, 1 errors
in the input, 2 usage or I/O errors.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# command -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "translate": ("rsl_bridge.cli", "translate a shader to OSL (same as rsl2osl)"),
    "reference": ("rsl_bridge.reference.cli", "evaluate a shader with the numpy reference "
                  "evaluator and write an image (no Blender needed)"),
    "render": ("rsl_bridge.cli_render", "render a shader headless with Cycles"),
    "compare": ("rsl_bridge.compare", "render with Cycles and compare with the reference"),
    "batch": ("rsl_bridge.cli_render", "render many shaders on a scene, with progress"),
    "maketx": ("rsl_bridge.maketx_cli", "build a MIP-mapped .tx texture with OpenImageIO's "
               "maketx"),
    "imager": ("rsl_bridge.cli_imager", "run an imager shader over a rendered image "
               "(the reference evaluator, no Blender needed)"),
}


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:
        raise _UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="rsl-bridge", description="RenderMan shaders in Blender: "
                     "translation, reference evaluation, headless renders, comparisons.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        mod = _load(module)
        if mod is not None:
            mod.add_arguments(p)
    return parser


def _load(module: str):
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name and (exc.name == module or module.startswith(exc.name + ".")
                         or exc.name.startswith(module)):
            return None  # this command is not built yet
        raise


def rsl_bridge_main(argv: list[str] | None = None) -> int:
    """The ``rsl-bridge`` entry point: ``main`` without tracebacks (exit 3 on a bug)."""
    from .cli import guarded

    return guarded(main, argv, "rsl-bridge")


def main(argv: list[str]) -> int:
    if argv[:1] == ["translate"]:
        from .cli import run_rsl2osl

        return run_rsl2osl(argv[1:])
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        print(f"rsl-bridge: error[E0003]: {exc}\n{parser.format_usage().rstrip()}",
              file=sys.stderr)
        return 2
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return 2
    mod = _load(args._module)
    if mod is None:
        print(f"rsl-bridge: error[E0003]: the '{args.command}' command is not available in "
              "this version", file=sys.stderr)
        return 2
    return int(mod.run(args))
