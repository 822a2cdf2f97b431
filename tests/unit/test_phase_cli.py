"""Bad input to the phase commands is one line naming the field, before any computation."""

import pytest
from typer.testing import CliRunner

from sleeperstudy.cli.app import app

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
        (["load", "--fmax", "-1"], "--fmax: -1"),
        (["load", "--set", "loading.fmin=9e4"], "loading.fmin"),
    ],
)
def test_bad_input_is_one_clear_line(tmp_path, args, needle):
    res = runner.invoke(app, args + ["--store", str(tmp_path)])
    assert res.exit_code == 2, res.output
    assert needle in res.output
    assert "Traceback" not in res.output
    assert not any(tmp_path.iterdir())  # nothing computed, nothing written
