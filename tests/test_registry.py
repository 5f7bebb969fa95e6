"""The activity registry: a kind is registered once, and only while a file can still name it
(before activeshell.io.config builds the [activity] section from the registered kinds)."""

import subprocess
import sys
import textwrap
from typing import Literal

import pytest

import activeshell.io.config  # noqa: F401 - the [activity] section is built: the kinds are fixed
from activeshell.activity import ACTIVITY_KINDS, ActivityPattern, Uniform, register
from activeshell.errors import ParameterError


def test_a_second_class_of_a_registered_kind_is_refused_and_the_first_stays():
    class Other(ActivityPattern):
        kind: Literal["uniform"] = "uniform"

    with pytest.raises(ParameterError, match=r"activity kind 'uniform' is registered already "
                       r"\(activeshell\.activity\.patterns\.Uniform\)"):
        register(Other)
    assert ACTIVITY_KINDS["uniform"] is Uniform
    assert register(Uniform) is Uniform   # the same class again is not a duplicate


def test_a_kind_registered_after_the_configuration_was_built_is_refused():
    class Late(ActivityPattern):
        kind: Literal["late"] = "late"

    with pytest.raises(ParameterError, match=r"activity kind 'late' is registered after "
                       r"activeshell\.io\.config built the \[activity\] section"):
        register(Late)
    assert "late" not in ACTIVITY_KINDS


def test_a_kind_registered_before_works_from_a_file_too(tmp_path):
    # in a fresh process, a pattern registered before the configuration is first imported is
    # a kind of the [activity] section: read from a file, validated with its own fields and
    # evaluated (ζ = 1 + 2 z here, at the poles of the unit sphere 3 and -1)
    script = textwrap.dedent("""
        from typing import Literal
        import numpy as np
        from activeshell.activity import ActivityPattern, register

        @register
        class Tilted(ActivityPattern):
            kind: Literal["tilted"] = "tilted"
            slope: float = 0.0

            def evaluate(self, x):
                return 1.0 + self.slope * x[:, 2]

        from activeshell.io.config import load_config

        config = load_config(__import__("sys").argv[1])
        poles = np.array([[0, 0, 1.0], [0, 0, -1.0]])
        print(type(config.activity).__name__, *config.activity(poles).tolist())
    """)
    path = tmp_path / "tilted.toml"
    path.write_text('[activity]\nkind = "tilted"\nslope = 2.0\n')
    out = subprocess.run([sys.executable, "-c", script, str(path)], capture_output=True,
                         text=True, check=True).stdout.split()
    assert out == ["Tilted", "3.0", "-1.0"]
