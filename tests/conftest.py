"""Shared fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data/openexr-images`` (relative to the repository root); skips when absent."""
    path = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "openexr-images"
    if not path.is_dir():
        pytest.skip(f"shared test data not found at {path}")
    return path.resolve()
