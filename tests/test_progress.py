"""One progress convention (tqdm on stderr, --quiet / --progress) and -v logging levels."""

from __future__ import annotations

import io
import logging

import pytest

from pinuam import executors
from pinuam.cli import build_parser, main


class _Tty(io.StringIO):
    def isatty(self):
        return True


def _run_bar(stream, **kw):
    bar = executors.ProgressBar(20, "rays", stream=stream, unit="ray", **kw)
    for i in range(1, 21):
        bar(i, 20)
    bar.close()
    return stream.getvalue()


def test_bar_is_silent_without_a_terminal():
    assert _run_bar(io.StringIO()) == ""


def test_bar_draws_on_a_terminal_or_when_forced():
    for text in (_run_bar(_Tty()), _run_bar(io.StringIO(), enabled=True)):
        assert "rays" in text and "20/20" in text and "100%" in text
        assert "\r" in text  # redrawn in place, one line


def test_quiet_silences_even_a_terminal():
    assert _run_bar(_Tty(), enabled=False) == ""


def test_bar_notes_and_a_changing_total():
    buf = io.StringIO()
    with executors.ProgressBar(2, "paper", stream=buf, enabled=True, unit="run") as bar:
        bar(1, note="circle 3 DOF")
        bar(3, total=3, note="done")
    assert "3/3" in buf.getvalue() and "done" in buf.getvalue()


@pytest.mark.parametrize("command", ["paper", "workspace", "sweep"])
def test_every_long_command_has_the_progress_flags(command):
    parser = build_parser()
    extra = ["--output", "x.csv"] if command == "sweep" else []
    assert parser.parse_args([command, *extra]).progress is None
    assert parser.parse_args([command, *extra, "--quiet"]).progress is False
    assert parser.parse_args([command, *extra, "-q"]).progress is False
    assert parser.parse_args([command, *extra, "--no-progress"]).progress is False  # deprecated
    assert parser.parse_args([command, *extra, "--progress"]).progress is True
    with pytest.raises(SystemExit):
        parser.parse_args([command, *extra, "--quiet", "--progress"])
    sub = parser._subparsers._group_actions[0].choices[command]
    assert "--no-progress" not in sub.format_help()  # hidden


def test_verbose_levels():
    parser = build_parser()
    assert parser.parse_args(["info"]).verbose == 0
    assert parser.parse_args(["-v", "info"]).verbose == 1
    assert parser.parse_args(["-vv", "info"]).verbose == 2
    assert parser.parse_args(["info", "-vv"]).verbose == 2


@pytest.mark.parametrize(
    "flags, info, debug", [([], False, False), (["-v"], True, False), (["-vv"], True, True)]
)
def test_verbose_sets_the_pinuam_logger(flags, info, debug, capsys, monkeypatch):
    seen = {}

    def probe(args):
        log = logging.getLogger("pinuam.test")
        seen["level"] = logging.getLogger("pinuam").level
        log.info("an info line")
        log.debug("a debug line")
        log.warning("a warning line")
        return 0

    import pinuam.commands.info as info_cmd

    monkeypatch.setattr(info_cmd, "run", probe)
    assert main([*flags, "info"]) == 0
    err = capsys.readouterr().err
    assert ("pinuam: INFO: an info line" in err) is info
    assert ("pinuam: DEBUG: a debug line" in err) is debug
    assert "pinuam: WARNING: a warning line" in err
    assert (
        seen["level"]
        == {0: logging.WARNING, 1: logging.INFO, 2: logging.DEBUG}[len(flags) and len(flags[0]) - 1]
    )
    assert not logging.getLogger("pinuam").handlers  # removed after the command


def test_executor_choice_is_logged(capsys):
    argv = ["-v", "workspace", "--dof", "3", "--rays", "2", "--workers", "1", "--t-cap", "0.1"]
    assert main([*argv, "--json"]) == 0
    err = capsys.readouterr().err
    assert "pinuam: INFO: running 2 task(s) on the serial executor" in err


def test_workspace_draws_nothing_when_not_a_terminal(capsys):
    argv = ["workspace", "--dof", "3", "--rays", "2", "--workers", "1", "--t-cap", "0.1", "--json"]
    assert main(argv) == 0
    assert capsys.readouterr().err == ""
    assert main([*argv, "--progress"]) == 0
    assert "2/2" in capsys.readouterr().err
