"""The compiled core is built where CI requires it (no skipif here, on purpose).

``tests/test_fast.py`` skips its module when the extension is missing; this test must
not, or a broken build would pass CI green. CI (``.ci/run``) installs with
``PINUAM_REQUIRE_COMPILED=1``, which also makes ``setup.py`` fail instead of falling back.
"""

from __future__ import annotations

import os

from pinuam.sim import fast


def test_built_where_ci_requires_it() -> None:
    info = fast.build_info()
    if os.environ.get("PINUAM_REQUIRE_COMPILED") == "1":
        assert fast.available(), fast.unavailable_reason()
        assert info["available"] is True
        assert info["pinocchio_headers"].count(".") == 2
    else:
        assert info["available"] is fast.available()
        assert (fast.unavailable_reason() is None) is fast.available()
