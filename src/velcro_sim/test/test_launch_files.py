# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""The launch files load and describe the graph (needs ``launch``: a ROS install)."""

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
LAUNCH_FILES = [REPO / 'src' / 'velcro_sim' / 'launch' / 'demo.launch.py',
                REPO / 'src' / 'velcro_controller' / 'launch' / 'peeling.launch.py']

launch = pytest.importorskip(
    'launch', reason='the launch package is not on PyPI; this test runs on a ROS install')
pytest.importorskip('launch_ros', reason='launch_ros is not on PyPI (ROS install only)')


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_file_builds_a_description(path):
    spec = importlib.util.spec_from_file_location(path.stem.replace('.', '_'), path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    assert isinstance(description, launch.LaunchDescription)
    assert description.entities
