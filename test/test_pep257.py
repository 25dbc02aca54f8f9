# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The package's docstrings pass ament_pep257 (pydocstyle, ament convention)."""

from pathlib import Path

from ament_pep257.main import main
import pytest


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch):
    monkeypatch.chdir(Path(__file__).resolve().parent)
    rc = main(argv=['.'])
    assert rc == 0, 'Found code style errors / warnings'
