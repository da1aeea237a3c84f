"""docs/python.md runs as written: its ```python blocks, in order, in one namespace, from the
source folder (their paths are relative to it)."""
import os
import re

from conftest import SOURCE


def test_the_python_blocks_of_docs_python_md_run(monkeypatch, capsys):
    with open(os.path.join(SOURCE, "docs", "python.md")) as f:
        blocks = re.findall(r"^```python\n(.*?)^```", f.read(), flags=re.S | re.M)
    assert len(blocks) >= 4
    monkeypatch.chdir(SOURCE)
    namespace = {}
    for k, code in enumerate(blocks):
        exec(compile(code, f"docs/python.md block {k + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "11 bodies (66 coordinates)" in out  # the first block's check
    assert "boom cylinder 1.550 m: tip x from 5.680 to 6.436 m, bucket angle over 70.4 degrees" in out
