"""What every subcommand shares: a parser with the command's name, and errors as one line.

A user's mistake (a bad value, a missing file, a path that cannot be written) ends with one
line ``crs-gym CMD: error: ...`` on stderr and exit code 2, the convention of ``argparse``;
no traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

#: Exceptions that mean "the user's input was wrong", answered with a message and rc 2.
USER_ERRORS = (ValueError, TypeError, FileNotFoundError, NotADirectoryError, PermissionError)


def make_parser(name: str, doc: str | None) -> argparse.ArgumentParser:
    """An argument parser for subcommand ``name`` whose description is ``doc``'s first line."""
    return argparse.ArgumentParser(
        prog=f"crs-gym {name}",
        description=(doc or name).strip().splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )


def run_command(
    parser: argparse.ArgumentParser,
    handler: Callable[[argparse.Namespace], int | None],
    argv: Sequence[str] | None,
) -> int:
    """Parse ``argv`` and call ``handler``; a user error becomes one line on stderr and rc 2.

    :param parser: the subcommand's parser (``parser.error`` already exits with rc 2).
    :param handler: does the work with the parsed arguments; returns the exit code (None: 0).
    :param argv: the arguments after the subcommand's name (None: ``sys.argv[1:]``).
    """
    args = parser.parse_args(None if argv is None else list(argv))
    try:
        return handler(args) or 0
    except USER_ERRORS as err:
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{parser.prog}: interrupted; files already written are complete", file=sys.stderr)
        return 130
