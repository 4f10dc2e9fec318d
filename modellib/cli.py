"""The library's command line: list recipes, print a schema, build a model to a file.

``recipes`` lists the registered recipes, ``schema NAME`` prints a recipe's
parameter JSON schema and ``build NAME --set k=v -o FILE`` writes a model in
any format of `modellib.export.FORMATS` (``--rig``: the skinned glTF;
``--animation walk``: with a walk cycle). Each subcommand is one entry of
`COMMANDS` (an ``add_arguments`` and a ``run`` function); `main` runs a table
of them, so a program on top of the library can mount these commands beside
its own (the ``procmod`` console script of `service.cli` adds ``serve``).
Runnable as ``python -m modellib``; the library knows nothing of the web
service.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from . import __version__, recipes
from .errors import ExportError, ParameterError, ProcModelError
from .export import ANIMATIONS, FORMATS, PLAIN_FORMATS, export, rigged

EXIT_OK = 0
EXIT_FAILED = 1  # the build or the write failed
EXIT_USAGE = 2  # bad arguments, unknown recipe, invalid parameters


class UsageError(Exception):
    """A command-line mistake: the message is printed and the exit status is 2."""


@dataclass(frozen=True)
class Command:
    """A subcommand: its help line, how it declares its arguments, and what it runs."""

    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


# ---- procmod recipes -----------------------------------------------------------------


def _recipes_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print a JSON list instead")


def _recipes_run(args: argparse.Namespace) -> int:
    listed = [recipes.get(name) for name in recipes.names()]
    if args.json:
        rows = [
            {"name": r.name, "title": r.title, "version": r.version, "description": r.description}
            for r in listed
        ]
        print(json.dumps(rows, indent=2))
        return EXIT_OK
    width = max((len(r.name) for r in listed), default=0)
    for r in listed:
        print(f"{r.name:<{width}}  {r.title}")
    return EXIT_OK


# ---- procmod schema NAME -------------------------------------------------------------


def _schema_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("recipe", help="recipe name (see `procmod recipes`)")


def _schema_run(args: argparse.Namespace) -> int:
    print(json.dumps(_recipe(args.recipe).Params.model_json_schema(), indent=2))
    return EXIT_OK


# ---- procmod build NAME --------------------------------------------------------------


def _build_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("recipe", help="recipe name (see `procmod recipes`)")
    parser.add_argument(
        "--set",
        dest="values",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a parameter; VALUE is read as JSON when it parses (1.9, 3, true), "
        "else as a string; repeatable",
    )
    parser.add_argument(
        "-f",
        "--format",
        choices=list(PLAIN_FORMATS),
        help="output format (default: from the output file's extension, else glb)",
    )
    parser.add_argument(
        "--rig",
        action="store_true",
        help="add a skeleton in the part tree and skin the mesh to it (glb and gltf)",
    )
    parser.add_argument(
        "--animation",
        choices=sorted(ANIMATIONS),
        help="add a looping animation of the skeleton (implies --rig)",
    )
    parser.add_argument(
        "-o",
        "--output",
        help="output file, '-' for stdout (default: RECIPE.EXT in the current directory)",
    )


def _build_run(args: argparse.Namespace) -> int:
    recipe = _recipe(args.recipe)
    try:
        params = recipe.params(_parse_values(args.values))
    except ValidationError as err:
        raise UsageError(f"invalid parameters for {recipe.name}:\n{err}") from None
    fmt = FORMATS[args.format or _format_of(args.output)]
    if args.rig or args.animation:
        try:
            fmt = rigged(fmt, args.animation)
        except ExportError as err:
            raise UsageError(f"--rig: {err}") from None
    output = args.output or f"{recipe.name}{fmt.extension}"
    try:
        model = recipe.build(params)
    except ParameterError as err:
        raise UsageError(f"invalid parameters for {recipe.name}: {err}") from None
    canonical = recipes.canonical_params(params)
    metadata = {
        "recipe": recipe.name,
        "recipe_version": recipe.version,
        "params": canonical,
        "key": recipes.model_key(recipe, canonical),  # the service's key for the same build
        **recipe.measure(params, model),
    }
    body = export(model, fmt, metadata=metadata)
    if output == "-":
        sys.stdout.buffer.write(body)
        sys.stdout.buffer.flush()
    else:
        Path(output).write_bytes(body)
    print(
        f"{output}: {recipe.name} as {fmt.name}, {model.num_faces} faces, "
        f"{len(model.selections)} named parts, {len(body)} bytes",
        file=sys.stderr,
    )
    return EXIT_OK


def _parse_values(values: Sequence[str]) -> dict[str, Any]:
    parsed: dict[str, Any] = {}
    for item in values:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise UsageError(f"--set: expected NAME=VALUE, got {item!r}")
        try:
            parsed[name] = json.loads(text)
        except json.JSONDecodeError:
            parsed[name] = text
    return parsed


def _format_of(output: str | None) -> str:
    """The format whose extension ends ``output`` (the longest that does), else glb."""
    name = output.lower() if output and output != "-" else ""
    by_length = sorted(FORMATS.values(), key=lambda f: -len(f.extension))
    return next((f.name for f in by_length if name.endswith(f.extension)), "glb")


# ---- shared --------------------------------------------------------------------------


def _recipe(name: str) -> recipes.Recipe:
    try:
        return recipes.get(name)
    except recipes.UnknownRecipeError as err:
        raise UsageError(str(err)) from None


COMMANDS: dict[str, Command] = {
    "recipes": Command("list the registered recipes", _recipes_arguments, _recipes_run),
    "schema": Command("print a recipe's parameter JSON schema", _schema_arguments, _schema_run),
    "build": Command("build a model and write it to a file", _build_arguments, _build_run),
}


def parser(commands: Mapping[str, Command] = COMMANDS) -> argparse.ArgumentParser:
    """The argument parser with one subparser per entry of ``commands``."""
    top = argparse.ArgumentParser(
        prog="procmod", description="Procedural 3D models from parameterised recipes."
    )
    top.add_argument("--version", action="version", version=f"procmod {__version__}")
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, command in commands.items():
        command.add_arguments(sub.add_parser(name, help=command.help, description=command.help))
    return top


def main(argv: Sequence[str] | None = None, commands: Mapping[str, Command] = COMMANDS) -> int:
    """Run one of ``commands`` as ``argv`` (default: ``sys.argv[1:]``) names it.

    Returns the exit status: `EXIT_OK`, `EXIT_FAILED`, or `EXIT_USAGE` for a
    `UsageError` (argparse itself exits with 2 for malformed arguments).
    """
    args = parser(commands).parse_args(argv)
    try:
        return commands[args.command].run(args)
    except UsageError as err:
        print(f"procmod {args.command}: {err}", file=sys.stderr)
        return EXIT_USAGE
    except (ProcModelError, OSError) as err:
        print(f"procmod {args.command}: {err}", file=sys.stderr)
        return EXIT_FAILED
