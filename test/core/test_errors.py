"""The one-line domain errors and the one wording of an error about a file."""

from __future__ import annotations

import pickle

from thrust_estimator.core.errors import ParameterError, in_file


def test_parameter_error_is_one_line_and_pickles() -> None:
    err = ParameterError("shaft.friction.kf1", -0.397, "must be > 0")
    assert str(err) == "shaft.friction.kf1 = -0.397: must be > 0"
    assert str(pickle.loads(pickle.dumps(err))) == str(err)


def test_in_file_names_the_file_once() -> None:
    assert in_file("p.yaml", "x = 1: must be > 2") == "p.yaml: x = 1: must be > 2"
    assert in_file("p.yaml", "p.yaml: no parameters for node 'n'") == "p.yaml: no parameters for node 'n'"
