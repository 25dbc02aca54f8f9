# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The workspace-level tests pass ament_flake8 (the settings of ament_lint)."""

from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    monkeypatch.chdir(Path(__file__).resolve().parent)
    rc, errors = main_with_errors(argv=['.'])
    assert rc == 0, 'Found %d code style errors / warnings:\n' % len(errors) + \
        '\n'.join(errors)
