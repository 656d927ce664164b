"""Registers the ``thrust_estimator`` pytest plugin where its entry point is not installed yet."""

from __future__ import annotations

import pytest

from thrust_estimator.testing.plugin import register


def pytest_configure(config: pytest.Config) -> None:
    """Register the harness fixtures (a no-op when the entry point already did)."""
    register(config)
