"""docs/extending.md is executed: every ```python block, in order, in one namespace."""

from __future__ import annotations

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "extending.md"


def python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.M | re.S)


def test_extending_md_runs(capsys):
    blocks = python_blocks(DOC.read_text())
    assert len(blocks) >= 4
    namespace: dict = {"__name__": "extending"}
    for i, code in enumerate(blocks):
        exec(compile(code, f"{DOC.name}[block {i}]", "exec"), namespace)
    out = capsys.readouterr().out
    assert "damped-least-squares" in out and "which k0" not in out
    assert "k0 given beside the nullspace controller instance" in out
