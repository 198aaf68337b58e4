"""Shared fixtures: models are cheap (ms) but reused to keep the suite quick."""

from __future__ import annotations

from pathlib import Path

import pytest

import pinuam

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def uam3():
    return pinuam.UAM.planar(3)


@pytest.fixture(scope="session")
def uam4():
    return pinuam.UAM.planar(4)


@pytest.fixture(scope="session")
def paper_results():
    """All 12 paper runs (about 3 s), shared by the reproduction tests."""
    from pinuam.paper import run_cases

    return run_cases()
