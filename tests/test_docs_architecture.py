"""docs/architecture.md is executed: every ```python block, in order, in one namespace."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from pinuam.sim import fast

DOC = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"


@pytest.mark.skipif(not fast.available(), reason=str(fast.unavailable_reason()))
def test_architecture_md_runs(capsys):
    blocks = re.findall(r"^```python\n(.*?)^```", DOC.read_text(), flags=re.M | re.S)
    assert len(blocks) >= 3
    namespace: dict = {"__name__": "architecture"}
    for i, code in enumerate(blocks):
        exec(compile(code, f"{DOC.name}[block {i}]", "exec"), namespace)
    out = capsys.readouterr().out
    assert "compiled time_cap" in out and "joint_limit" in out
