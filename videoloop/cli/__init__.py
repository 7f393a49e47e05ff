"""The ``videoloop`` command line: a thin click layer over the library.

Each sub-command lives in its own module of this package and is registered
on :data:`cli` below. :func:`main` runs the group, turning every
:class:`~videoloop.errors.VideoloopError` into one line on stderr and its
documented exit code, and Ctrl-C / SIGTERM into 130 / 143.
"""

from __future__ import annotations

import errno
import importlib
import os
import signal
import sys
import traceback

#: Read by OpenBLAS and OpenCV when they load, so set before anything imports numpy or cv2
#: (a user's own value wins). Both keep idle worker threads spinning after each call: OpenBLAS
#: for 2^28 cycles, OpenCV's pool for 2000-10000 rounds. Beside the decoder's threads and the
#: analysis, which keep the cores busy with whole frames, that spinning was 4% (OpenBLAS) and
#: 2-3% (sched_yield in the kernel) of a 720p find's CPU (``python -m benchmarks.cpu_shares``);
#: without it a 10 s find used 5-8% less CPU (README, "Memory and speed"). Matrix products and
#: OpenCV's parallel loops still use every core; their threads sleep as soon as they are done.
IDLE_THREAD_SETTINGS = {
    "OPENBLAS_THREAD_TIMEOUT": "4",  # 2^4 cycles, OpenBLAS's smallest
    "OPENCV_THREAD_POOL_ACTIVE_WAIT_WORKER": "0",
    "OPENCV_THREAD_POOL_ACTIVE_WAIT_MAIN": "0",
}
for _name, _value in IDLE_THREAD_SETTINGS.items():
    os.environ.setdefault(_name, _value)

import click  # noqa: E402

from ..errors import (  # noqa: E402
    EXIT_BUG,
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    EXIT_USAGE,
    Interrupted,
    NoLoopFound,
    VideoloopError,
    one_line,
)

__all__ = ["cli", "main"]


#: Set by ``--debug``: an internal error (a bug) shows its traceback.
_DEBUG = {"on": False}


#: Each sub-command and where it lives. Commands are imported when they run
#: (click's lazy group), so that Ctrl-C / SIGTERM handlers are in place
#: before the heavy imports (the analysis stack takes 0.5-1 s to import), and
#: one command never pays for another's imports.
COMMANDS = {
    "find": "videoloop.cli.find:find",
    "export": "videoloop.cli.export:export",
    "splice": "videoloop.cli.export:splice",
    "composite": "videoloop.cli.export:composite",
    "sheet": "videoloop.cli.sheet:sheet",
    "batch": "videoloop.cli.batch:batch",
    "survey": "videoloop.cli.survey:survey",
    "library": "videoloop.cli.library:library",
    "mocap": "videoloop.cli.mocap:mocap",
    "style": "videoloop.cli.style:style",
}


class _LazyGroup(click.Group):
    def list_commands(self, ctx):
        return sorted({*COMMANDS, *self.commands})

    def get_command(self, ctx, name):
        if name in self.commands:
            return self.commands[name]
        if name not in COMMANDS:
            return None
        module, attr = COMMANDS[name].split(":")
        return getattr(importlib.import_module(module), attr)


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="videoloop")
@click.option("--debug", is_flag=True, help="Show the traceback of an internal error (a bug in videoloop).")
def cli(debug: bool) -> None:
    """Find the seamless cycle in footage of a moving person or animal.

    \b
    Exit codes:
      0 good loop / success     2 bad usage          3 no good loop (report written)
      4 input unreadable        5 no subject found   6 output refused
      1 internal error (a bug; --debug shows the traceback)
      130 interrupted (Ctrl-C)  143 terminated (SIGTERM)
    """
    _DEBUG["on"] = debug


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
        click.echo(f"videoloop: {one_line(err)}", err=True)
        code = err.exit_code
    except NoLoopFound as err:  # a verdict, not a failure: the report was written
        click.echo(f"videoloop: {one_line(err)}", err=True)
        code = err.exit_code
    except VideoloopError as err:  # one line, long paths shortened (errors.one_line), here only
        click.echo(f"videoloop: error: {one_line(err)}", err=True)
        code = err.exit_code
    except OSError as err:
        if err.errno != errno.ENAMETOOLONG:
            code = _internal_error(err)
        else:  # a name longer than the file system allows: the user's, not a bug
            name = str(err.filename or "")
            click.echo(
                f"videoloop: error: {one_line(name)}: file name too long for the file system", err=True
            )
            code = EXIT_USAGE
    except (KeyboardInterrupt, _CtrlC):
        click.echo("videoloop: interrupted; temporary files removed, earlier outputs untouched", err=True)
        code = EXIT_INTERRUPTED
    except _Terminated:
        click.echo("videoloop: terminated; temporary files removed, earlier outputs untouched", err=True)
        code = EXIT_TERMINATED
    except Exception as err:  # anything else is a bug in videoloop, not the user's mistake
        # unless it wraps a signal: Python turns an exception raised while a
        # class is being made (a lazy import at the moment of Ctrl-C) into a
        # RuntimeError whose cause is the signal's
        signalled = _signal_in(err)
        if signalled is _Terminated:
            click.echo("videoloop: terminated; temporary files removed, earlier outputs untouched", err=True)
            code = EXIT_TERMINATED
        elif signalled is not None:
            click.echo("videoloop: interrupted; temporary files removed, earlier outputs untouched", err=True)
            code = EXIT_INTERRUPTED
        else:
            code = _internal_error(err)
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)
    sys.exit(code)


def _signal_in(err: BaseException):
    """The signal exception (``_CtrlC``, ``KeyboardInterrupt``, ``_Terminated``) in `err`'s causes, if any."""
    seen = set()
    while err is not None and id(err) not in seen:
        seen.add(id(err))
        if isinstance(err, (_CtrlC, KeyboardInterrupt, _Terminated)):
            return type(err) if not isinstance(err, KeyboardInterrupt) else _CtrlC
        err = err.__cause__ or err.__context__
    return None


def _internal_error(err: BaseException) -> int:
    if _DEBUG["on"]:
        traceback.print_exc()
    where = "" if _DEBUG["on"] else "; run with --debug for the traceback"
    click.echo(
        f"videoloop: internal error (a bug, please report it): {type(err).__name__}: {one_line(err)}{where}",
        err=True,
    )
    return EXIT_BUG
