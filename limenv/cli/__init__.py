"""The ``limenv`` console command.

Each subcommand lives in its own module of this package and defines
``register(subparsers)``, which adds its parser and sets ``func`` (called with
the parsed arguments, returning an exit code). Modules are discovered here, so
adding a subcommand never touches this file.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys

SIGPIPE_STATUS = 141  # 128 + SIGPIPE (13): the exit status of a tool ended by a closed pipe


def command_names() -> list[str]:
    """The subcommands (the public modules of this package), sorted."""
    return sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every subcommand, or of ``only`` (a subcommand's name): then only its
    module is imported, which keeps the start of ``limenv COMMAND`` short."""
    parser = argparse.ArgumentParser(
        prog="limenv",
        description="LIM metro train / elevated bridge simulator (LimBridge-v0).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in command_names():
        if only is None or name == only:
            importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def _command_of(argv: list[str]) -> str | None:
    """The subcommand ``argv`` names, if its first word is one (else None: the whole
    parser answers, for ``--help`` and for errors)."""
    if argv and argv[0] in command_names():
        return argv[0]
    return None


def main(argv: list[str] | None = None) -> int:
    try:
        code = _dispatch(argv)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except BrokenPipeError:  # the reader went away (`limenv ... | head`): stop quietly
        # the interpreter flushes stdout again at exit; point it at /dev/null first
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return SIGPIPE_STATUS


def _dispatch(argv: list[str] | None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(_command_of(argv)).parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:  # configuration errors: one clear line, no traceback
        print(f"limenv {args.command}: error: {exc}", file=sys.stderr)
        return 2

if __name__ == "__main__":
    sys.exit(main())
