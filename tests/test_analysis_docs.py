"""The Python example of docs/analysis.md runs and says what it claims."""

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "analysis.md"


def test_docs_example_runs(tmp_path, monkeypatch, capsys):
    block = re.search(r"```python\n(.*?)```", DOC.read_text(), re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(block, str(DOC), "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("rolling-planar")
    assert out[3] == "rolling-planar"
    assert (tmp_path / "rolling.nc").exists() and (tmp_path / "beat.gif").exists()
    assert (tmp_path / "figures" / "kymographs.png").exists()
