"""The ``videoloop`` command line: a thin click layer over the library.

Each sub-command lives in its own module of this package and is registered
on :data:`cli` below. :func:`main` runs the group, turning every
:class:`~videoloop.errors.VideoloopError` into one line on stderr and its
documented exit code, and Ctrl-C / SIGTERM into 130 / 143.
"""

from __future__ import annotations

import signal
import sys

import click

from ..errors import EXIT_INTERRUPTED, EXIT_TERMINATED, EXIT_USAGE, Interrupted, VideoloopError

__all__ = ["cli", "main"]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="videoloop")
def cli() -> None:
    """Find the seamless cycle in footage of a moving person or animal.

    \b
    Exit codes:
      0 good loop / success     2 bad usage          3 no good loop (report written)
      4 input unreadable        5 no subject found   6 output refused
      130 interrupted (Ctrl-C)  143 terminated (SIGTERM)
    """


def _register() -> None:
    from . import find as _find

    cli.add_command(_find.find)
    from . import export as _export

    cli.add_command(_export.export)
    cli.add_command(_export.splice)
    cli.add_command(_export.composite)
    from . import sheet as _sheet

    cli.add_command(_sheet.sheet)
    from . import library as _library

    cli.add_command(_library.library)
    from . import mocap as _mocap

    cli.add_command(_mocap.mocap)
    from . import style as _style

    cli.add_command(_style.style)
    from .batch import batch as _batch

    cli.add_command(_batch)
    from . import survey as _survey

    cli.add_command(_survey.survey)


_register()


class _Terminated(BaseException):
    pass


class _CtrlC(BaseException):
    """Ctrl-C, raised by our handler rather than as KeyboardInterrupt: click
    would print an empty line before turning that into Abort."""


def _on_sigterm(signum, frame):  # pragma: no cover - exercised in a subprocess test
    raise _Terminated()


def _on_sigint(signum, frame):  # pragma: no cover - exercised in a subprocess test
    raise _CtrlC()


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``videoloop`` console script."""
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    previous_int = signal.signal(signal.SIGINT, _on_sigint)
    try:
        code = cli.main(args=argv, standalone_mode=False) or 0
    except click.exceptions.Abort:
        click.echo("videoloop: interrupted; temporary files removed, earlier outputs untouched", err=True)
        code = EXIT_INTERRUPTED
    except click.ClickException as err:
        err.show()
        code = EXIT_USAGE if isinstance(err, click.UsageError) else err.exit_code
    except click.exceptions.Exit as err:
        code = err.exit_code
    except Interrupted as err:
        click.echo(f"videoloop: {err}", err=True)
        code = err.exit_code
    except VideoloopError as err:
        click.echo(f"videoloop: error: {err}", err=True)
        code = err.exit_code
    except (KeyboardInterrupt, _CtrlC):
        click.echo("videoloop: interrupted; temporary files removed, earlier outputs untouched", err=True)
        code = EXIT_INTERRUPTED
    except _Terminated:
        click.echo("videoloop: terminated; temporary files removed, earlier outputs untouched", err=True)
        code = EXIT_TERMINATED
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)
    sys.exit(code)
