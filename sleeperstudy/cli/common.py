"""Shared CLI helpers: one-line errors, JSON output, progress that is quiet off a terminal."""

from __future__ import annotations

import json
import os
import re
import sys
import time
from contextlib import contextmanager

import typer
from typer.core import TyperGroup

try:  # typer >= 0.2x carries its own copy of click, whose exceptions its parser raises
    from typer._click.exceptions import BadParameter, UsageError
except ImportError:  # pragma: no cover - an older typer parses with click itself
    from click.exceptions import BadParameter, UsageError

from ..errors import SleeperstudyError
from ..study.lock import BUSY_POLICIES
from ..study.progress_lines import log_interval, progress_line, stage_line


class UserError(SleeperstudyError):
    """An error the user can fix; printed as one line, exit status 2."""


IfBusyOpt = typer.Option(
    "skip", "--if-busy", help="a run another process is writing: skip it (one line naming the holder) or wait for it"
)


def busy_policy(value: str) -> str:
    """``--if-busy`` checked: ``skip`` or ``wait``."""
    if value not in BUSY_POLICIES:
        raise UserError(f"--if-busy: {value!r} -- allowed: {', '.join(BUSY_POLICIES)}")
    return value


@contextmanager
def clean_errors():
    """Turn the project's expected failures into one clear line instead of a traceback."""
    import warnings

    from pydantic import ValidationError

    def one_line(message, category, filename, lineno, line=None):
        return f"warning: {message}\n"

    previous = warnings.formatwarning
    warnings.formatwarning = one_line  # e.g. a fixed dt above the stable limit: one line
    try:
        yield
    except ValidationError as e:
        from ..config.field_errors import format_validation_error

        _say_errors(format_validation_error(e))
        raise typer.Exit(2) from None
    except SleeperstudyError as e:  # UserError and every error the project raises on purpose
        _say_errors(str(e))
        raise typer.Exit(2) from None
    except KeyboardInterrupt as e:
        # a stop signal's request (protocols.stop) was met with a checkpoint at the last chunk
        what = f"{e}" if getattr(e, "signum", None) else "interrupted: the last checkpoint is kept"
        typer.echo(f"{what}; run the same command again to resume", err=True)
        raise typer.Exit(128 + getattr(e, "signum", 2)) from None
    except typer.Exit:
        raise
    except Exception as e:  # noqa: BLE001 - a bug: still one line, the traceback on request
        if os.environ.get("SLEEPERSTUDY_DEBUG"):
            raise
        typer.echo(f"internal error: {type(e).__name__}: {e} (set SLEEPERSTUDY_DEBUG=1 for the traceback)", err=True)
        raise typer.Exit(3) from None
    finally:
        warnings.formatwarning = previous


def _say_errors(text: str) -> None:
    """One ``error:`` line per problem."""
    for line in text.splitlines() or [""]:
        typer.echo(f"error: {line}", err=True)


def usage_line(err: UsageError) -> str:
    """A command-line parse error as one line, ``--fmax: 'abc' -- <what is wrong>; in kN``."""
    where = f" (see `{err.ctx.command_path} --help`)" if err.ctx is not None else ""
    param = getattr(err, "param", None)
    if not isinstance(err, BadParameter) or param is None:
        return err.format_message().rstrip(".") + where
    name = max(param.opts, key=len) if param.opts else param.human_readable_name
    problems = getattr(err.__cause__, "errors", lambda: [])()  # typer checks values with pydantic
    value = f" {problems[0]['input']!r}" if problems and "input" in problems[0] else ""
    unit = re.search(r"\[([^\]]+)\]", getattr(param, "help", None) or "")
    return f"{name}:{value} -- {err.message.rstrip('.')}" + (f"; in {unit.group(1)}" if unit else "") + where


class OneLineErrors(TyperGroup):
    """The command group: parse errors (a bad number, an unknown option) are one
    ``error:`` line, exit status 2, like every other error, instead of Typer's framed box."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except UsageError as err:
            typer.echo(f"error: {usage_line(err)}", err=True)
            raise typer.Exit(2) from None


def emit(data: dict, as_json: bool, human: str) -> None:
    if as_json:
        typer.echo(json.dumps(data, indent=2, default=float))
    else:
        typer.echo(human)


class Progress:
    """A phase's progress on stderr: on a terminal one refreshed line (stage, simulated time,
    steps/s, ETA of the stage and of the run); off a terminal (a log) one line per stage and
    a progress line every ``SLEEPERSTUDY_PROGRESS_EVERY`` s (default 30)."""

    def __init__(self, key: str = "", enabled: bool | None = None, stream=None, log: bool | None = None):
        self.stream = stream or sys.stderr
        self.terminal = self.stream.isatty() if log is None else not log
        self.enabled = True if enabled is None else enabled
        self.key = key
        self.every = 0.5 if self.terminal else log_interval()
        self._last = time.time()

    def update(self, record: dict) -> None:
        """A record of sleeperstudy.protocols.progress."""
        if not self.enabled:
            return
        now = time.time()
        if record.get("event") == "stage" and not self.terminal:
            self._write(stage_line(self.key, record) + "\n")
            return
        if now - self._last < self.every:
            return
        self._last = now
        line = progress_line(self.key, record)
        self._write(f"\r{line} " if self.terminal else line + "\n")

    def _write(self, text: str) -> None:
        self.stream.write(text)
        self.stream.flush()

    def done(self, line: str = "") -> None:
        if self.enabled and self.terminal:
            self._write("\r" + line.ljust(80) + "\n")
