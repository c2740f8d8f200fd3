"""``flagellum phasemap``: points, difference maps, overlays, and the command's exit codes.

The catalogues here are written by hand (a table and a sweep description), so the map
is checked against known labels without simulating.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flagellum.cli import app
from flagellum.viz.phasemap import Catalogue, _growth_contour, points

runner = CliRunner()
K2, K4 = 2 * math.pi, 4 * math.pi


def catalogue(folder: Path, rows: list[tuple], highlight: list | None = None,
              keys: tuple[str, ...] = ("driving.k", "driving.S", "driving.A")) -> Path:
    """A catalogue of rows (k, S, A, status, beat_type, growth)."""
    folder.mkdir(parents=True)
    lines = [",".join(keys) + ",status,beat_type,growth_per_beat,growth_trend,run_file,reason"]
    for k, s, a, status, beat, g in rows:
        lines.append(f"{k!r},{s},{a},{status},{beat or ''},{'' if g is None else g},"
                     f"{'grows' if g and g > 0 else 'decays'},runs/x.nc,")
    (folder / "runs.csv").write_text("\n".join(lines) + "\n")
    (folder / "sweep.json").write_text(json.dumps({"keys": list(keys), "axes": {},
                                                   "highlight": highlight or []}))
    return folder


def grid(beat_at, ks=(K2, K4), s_values=(2, 3, 4), a_values=(5, 10)) -> list[tuple]:
    return [(k, s, a, "done", beat_at(k, s, a), 0.1 * (s - 3)) for k in ks for s in s_values
            for a in a_values]


def planar_or_helical(k, s, a):
    return "helical" if (k == K4 and s == 3 and a == 10) else "planar"


def test_points_carry_the_panel_keys_and_labels(tmp_path):
    rows = grid(planar_or_helical)
    rows[0] = (K2, 2, 5, "failed", None, None)
    cat = catalogue(tmp_path / "a", rows)
    pts = points([Catalogue(cat)], "driving.S", "driving.A")
    assert len(pts) == 12
    assert {p["driving.k"] for p in pts} == {K2, K4}
    assert pts[0]["label"] == "failed"
    helical = [(p["driving.k"], p["x"], p["y"]) for p in pts if p["label"] == "helical"]
    assert helical == [(K4, 3, 10)]


def test_difference_map_marks_exactly_the_points_that_differ(tmp_path):
    a = catalogue(tmp_path / "a", grid(planar_or_helical))
    b = catalogue(tmp_path / "b", grid(lambda k, s, a: "planar", ks=(K4,)))
    pts = points([Catalogue(a), Catalogue(b)], "driving.S", "driving.A")
    differ = [(p["driving.k"], p["x"], p["y"]) for p in pts if p["agree"] is False]
    assert differ == [(K4, 3, 10)]
    assert all(p["other"] is None for p in pts if p["driving.k"] == K2)  # not in b
    assert all(p["agree"] for p in pts if p["driving.k"] == K4 and (p["x"], p["y"]) != (3, 10))


def test_the_compared_setting_is_not_matched_on(tmp_path):
    keys = ("fluid.tensors", "driving.S", "driving.A")
    a = catalogue(tmp_path / "a", [("authors", 2, 5, "done", "helical", None)], keys=keys)
    b = catalogue(tmp_path / "b", [("swan-brady", 2, 5, "done", "planar", None)], keys=keys)
    (pt,) = points([Catalogue(a), Catalogue(b)], "driving.S", "driving.A")
    assert (pt["label"], pt["other"], pt["agree"]) == ("helical", "planar", False)


def test_growth_contour_is_drawn_where_the_rate_changes_sign(tmp_path):
    from matplotlib.figure import Figure

    cat = Catalogue(catalogue(tmp_path / "a", grid(planar_or_helical, ks=(K2,))))
    pts = points([cat], "driving.S", "driving.A")
    ax = Figure().subplots()
    _growth_contour(ax, pts)
    assert ax.collections  # the zero contour between S = 2 (decays) and S = 4 (grows)
    flat = Figure().subplots()
    _growth_contour(flat, [{**p, "growth_per_beat": -1.0} for p in pts])
    assert not flat.collections  # nowhere unstable: no contour


def test_command_writes_the_map_and_the_json(tmp_path):
    hl = [{"label": "path", "points": [[2, 5], [4, 10]], "where": {"driving.k": K4}}]
    cat = catalogue(tmp_path / "a", grid(planar_or_helical), highlight=hl)
    out = tmp_path / "map.png"
    res = runner.invoke(app, ["phasemap", str(cat), "-o", str(out), "--growth", "--json"])
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads(res.stdout)
    assert len(data["points"]) == 12 and data["x"] == "driving.S"


@pytest.mark.parametrize(("args", "code", "words"), [
    (["{missing}", "-o", "{out}"], 2, "not a sweep catalogue"),
    (["{cat}", "-o", "{out}", "--x", "driving.Q"], 2, "no column 'driving.Q'"),
    (["{cat}"], 2, "--output"),
    (["{cat}", "-o", "{tmp}/map.jpg"], 2, "must end in"),
    (["{cat}", "-o", "{existing}"], 4, "already exists; pass --force"),
    (["{cat}", "-o", "{tmp}/no/such/map.png"], 4, "does not exist"),
])
def test_bad_input_exits_with_the_agreed_codes(tmp_path, args, code, words):
    cat = catalogue(tmp_path / "a", grid(planar_or_helical))
    existing = tmp_path / "old.png"
    existing.write_bytes(b"old")
    subs = {"missing": tmp_path / "nothing", "out": tmp_path / "m.png", "cat": cat,
            "tmp": tmp_path, "existing": existing}
    res = runner.invoke(app, ["phasemap", *[a.format(**subs) for a in args]])
    assert res.exit_code == code, res.output
    assert words in " ".join(res.output.split())
    assert existing.read_bytes() == b"old"


def test_force_overwrites(tmp_path):
    cat = catalogue(tmp_path / "a", grid(planar_or_helical))
    out = tmp_path / "map.png"
    out.write_bytes(b"old")
    res = runner.invoke(app, ["phasemap", str(cat), "-o", str(out), "--force"])
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:4] == b"\x89PNG"
