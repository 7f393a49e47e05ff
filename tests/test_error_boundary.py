"""The CLI's one error boundary: user errors are one line and their code; a bug is exit 1."""

from __future__ import annotations

import click
import pytest

from videoloop import cli as cli_module
from videoloop.errors import EXIT_BUG, EXIT_INTERRUPTED, EXIT_TERMINATED, EXIT_USAGE, BadOption


def _run(capsys, raiser, *args):
    @click.command("boom")
    def boom():
        raiser()

    cli_module.cli.add_command(boom)
    try:
        with pytest.raises(SystemExit) as e:
            cli_module.main([*args, "boom"])
    finally:
        cli_module.cli.commands.pop("boom", None)
        cli_module._DEBUG["on"] = False
    return e.value.code, capsys.readouterr().err


def _bug():
    raise ValueError("an internal check failed")


def test_a_bug_is_exit_1_in_one_line(capsys):
    code, err = _run(capsys, _bug)
    assert code == EXIT_BUG and len(err.splitlines()) == 1
    assert "internal error" in err and "--debug" in err and "Traceback" not in err


def test_debug_shows_the_traceback(capsys):
    code, err = _run(capsys, _bug, "--debug")
    assert code == EXIT_BUG and "Traceback" in err and "an internal check failed" in err


def test_a_users_bad_option_is_exit_2(capsys):
    def bad():
        raise BadOption("--start 500 is outside the clip's frames 0..99")

    code, err = _run(capsys, bad)
    assert (
        code == EXIT_USAGE
        and err.strip() == "videoloop: error: --start 500 is outside the clip's frames 0..99"
    )


@pytest.mark.parametrize(
    "signal_cls, expected", [("_CtrlC", EXIT_INTERRUPTED), ("_Terminated", EXIT_TERMINATED)]
)
def test_a_signal_wrapped_by_python_is_still_the_signal(capsys, signal_cls, expected):
    """Ctrl-C during a lazy import inside a class body reaches us as RuntimeError from it."""

    def wrapped():
        try:
            raise getattr(cli_module, signal_cls)()
        except BaseException as err:
            raise RuntimeError("Error calling __set_name__ on 'cached_property' instance") from err

    code, err = _run(capsys, wrapped)
    assert code == expected and len(err.splitlines()) == 1 and "internal error" not in err
