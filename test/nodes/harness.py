"""The package's tests take their harness from :mod:`thrust_estimator.testing` (its one home).

Kept so that the tests under test/nodes/ can go on importing it as
``from harness import RosHarness``; new tests use the pytest fixtures of
``thrust_estimator.testing.plugin`` (docs/testing.md).
"""

from __future__ import annotations

from thrust_estimator.testing.harness import RosHarness

__all__ = ["RosHarness"]
