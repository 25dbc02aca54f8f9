# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""docs/parameters.md is generated from the config dataclasses and is current."""

from pathlib import Path

from velcro_eval import param_docs

DOC = Path(__file__).resolve().parents[3] / 'docs' / 'parameters.md'


def test_parameter_docs_are_current():
    assert param_docs.main(['--check', '--out', str(DOC)]) == 0, \
        'run python -m velcro_eval.param_docs'


def test_every_parameter_has_a_reason():
    text = param_docs.render()
    assert 'FilterConfig.' not in text and 'PlannerConfig.' not in text
