"""
Locate robot descriptions (URDF files) without ROS or a network.

The arm models come from ``example-robot-data``: on a ROS install it lives in
the ament prefix (``share/example-robot-data``); from PyPI it is a cmeel wheel
that puts the same tree under ``<site-packages>/cmeel.prefix/share``. An
explicit file always wins (the ``VELCRO_URDF`` environment variable or the
``urdf_path`` argument), so a real robot's calibrated URDF can be used.
"""

import os
from pathlib import Path
import sys
from typing import Iterable, Optional

#: Relative paths of the URDFs that example-robot-data ships, by short name.
KNOWN_URDFS = {
    'ur3': 'ur_description/urdf/ur3_robot.urdf',
    'ur5': 'ur_description/urdf/ur5_robot.urdf',
    'ur10': 'ur_description/urdf/ur10_robot.urdf',
}


def _candidate_roots() -> Iterable[Path]:
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            yield Path(prefix) / 'share' / 'example-robot-data' / 'robots'
    for entry in sys.path:
        path = Path(entry)
        if path.name == 'site-packages' and path.parent.parent.name == 'cmeel.prefix':
            yield path.parents[2] / 'share' / 'example-robot-data' / 'robots'
        yield path / 'cmeel.prefix' / 'share' / 'example-robot-data' / 'robots'


def find_urdf(robot: str = 'ur5', urdf_path: Optional[str] = None) -> Path:
    """
    Return the path of a robot's URDF.

    Parameters
    ----------
    robot
        A short name of :data:`KNOWN_URDFS` (ignored when a path is given).
    urdf_path
        An explicit URDF file; the ``VELCRO_URDF`` environment variable is
        used when this is empty.

    Raises
    ------
    FileNotFoundError
        With the list of places searched, if no file is found.

    """
    explicit = urdf_path or os.environ.get('VELCRO_URDF', '')
    if explicit:
        path = Path(explicit)
        if not path.is_file():
            raise FileNotFoundError(f'URDF file {path} does not exist')
        return path
    if robot not in KNOWN_URDFS:
        raise FileNotFoundError(
            f'unknown robot {robot!r}; known: {sorted(KNOWN_URDFS)} (or pass a URDF path)')
    searched = []
    for root in _candidate_roots():
        candidate = root / KNOWN_URDFS[robot]
        if candidate.is_file():
            return candidate
        searched.append(str(root))
    raise FileNotFoundError(
        f'no URDF for {robot!r} (example-robot-data) in: {", ".join(searched) or "nowhere"}')
