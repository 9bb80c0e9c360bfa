"""Checks the command-line tests of tests/app share."""
from __future__ import annotations

import pytest


@pytest.fixture
def refused(capsys):
    """refused(*parts): stderr is one line, no traceback, naming every part."""
    def check(*parts: str) -> str:
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "Traceback" not in err, err
        for part in parts:
            assert part in err, err
        return err
    return check
