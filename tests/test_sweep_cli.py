"""``flagellum sweep`` on the command line: the plan, bad input, an unwritable catalogue."""

from __future__ import annotations

import json
import os

import pytest
from typer.testing import CliRunner

from flagellum.cli import app

runner = CliRunner()


def sweep_file(tmp_path, body='[axes]\n"driving.S" = [2, 3]\n"driving.A" = [5, 10, 15]\n'):
    path = tmp_path / "s.toml"
    path.write_text(body)
    return path


def test_dry_run_prints_the_plan_and_runs_nothing(tmp_path):
    res = runner.invoke(app, ["sweep", str(sweep_file(tmp_path)), "--dry-run"])
    assert res.exit_code == 0, res.output
    plan = json.loads(res.stdout)
    assert plan["points"] == 6 and plan["to_run"] == 6
    assert not (tmp_path / "s").exists()  # nothing written


@pytest.mark.parametrize(("body", "args", "words"), [
    ('[axes]\n"driving.Z" = [1]\n', [], "[driving] has no key 'Z'"),
    ("[axes\n", [], "cannot read sweep file"),
    ('[axes]\n"driving.S" = [2]\n', ["--serial", "--workers", "2"], "choose one of"),
])
def test_bad_input_exits_2_with_one_clear_message(tmp_path, body, args, words):
    res = runner.invoke(app, ["sweep", str(sweep_file(tmp_path, body)), *args])
    assert res.exit_code == 2, res.output
    assert words in " ".join(res.output.split())


def test_missing_sweep_file_exits_2(tmp_path):
    res = runner.invoke(app, ["sweep", str(tmp_path / "none.toml")])
    assert res.exit_code == 2
    assert "does not exist" in res.output


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write a read-only folder")
def test_unwritable_catalogue_exits_4(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        res = runner.invoke(app, ["sweep", str(sweep_file(tmp_path)), "--catalogue",
                                  str(ro / "cat"), "-q"])
    finally:
        ro.chmod(0o700)
    assert res.exit_code == 4, res.output


def test_catalogue_in_place_of_a_file_exits_4(tmp_path):
    (tmp_path / "blocker").write_text("not a folder")
    res = runner.invoke(app, ["sweep", str(sweep_file(tmp_path)), "--catalogue",
                              str(tmp_path / "blocker"), "-q"])
    assert res.exit_code == 4, res.output
    assert "cannot write the catalogue" in " ".join(res.output.split())
