"""Bad input to the phase commands is one line naming the field, before any computation."""

import pytest
from typer.testing import CliRunner

from sleeperstudy.cli.app import app
from sleeperstudy.cli.common import UserError, clean_errors
from sleeperstudy.io.checkpoint import CheckpointError

runner = CliRunner()


@pytest.mark.parametrize(
    "args, needle",
    [
        (["prepare-bed", "--seed", "-3"], "--seed: -3"),
        (["prepare-bed", "--set", "ballast.E=-5"], "ballast.E: -5"),
        (["prepare-bed", "--set", "rainfall.target_height=3"], "rainfall.target_height"),
        (["prepare-bed", "--set", "clump.scale=20"], "clump.scale"),
        (["prepare-bed", "--preset", "huge"], "preset: unknown preset 'huge'"),
        (["prepare-bed", "--set", "ballast.colour=3"], "ballast.colour"),
        (["load", "--fmax", "-1"], "(--fmax): -1 kN"),
        (["load", "--set", "loading.fmin=9e4"], "loading.fmin"),
    ],
)
def test_bad_input_is_one_clear_line(tmp_path, args, needle):
    res = runner.invoke(app, args + ["--store", str(tmp_path)])
    assert res.exit_code == 2, res.output
    assert needle in res.output
    assert "Traceback" not in res.output
    assert not any(tmp_path.iterdir())  # nothing computed, nothing written


@pytest.mark.parametrize(
    "error, code, line",
    [
        (CheckpointError("resume: written for another configuration"), 2, "error: resume: written for another"),
        (UserError("--seed: -1 -- must be >= 0"), 2, "error: --seed: -1 -- must be >= 0"),
        (ValueError("a bug"), 3, "internal error: ValueError: a bug"),
        (RuntimeError("a bug"), 3, "internal error: RuntimeError: a bug"),
    ],
)
def test_only_the_projects_errors_are_user_errors(error, code, line, monkeypatch):
    """The project's errors (SleeperstudyError) are one ``error:`` line, exit 2; a bare
    ValueError or RuntimeError is a bug: exit 3, named as an internal error."""
    import typer

    monkeypatch.delenv("SLEEPERSTUDY_DEBUG", raising=False)
    cmd = typer.Typer()

    @cmd.command()
    def boom():
        with clean_errors():
            raise error

    @cmd.command()
    def other():
        pass

    res = runner.invoke(cmd, ["boom"])
    assert res.exit_code == code, res.output
    assert res.output.strip().startswith(line) and len(res.output.strip().splitlines()) == 1, res.output
