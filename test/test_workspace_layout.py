"""
The workspace is laid out as colcon and ``ros2 run`` expect.

Every package has a valid format-3 package.xml (parsed with catkin_pkg, the
parser colcon and rosdep use) whose name matches its folder; the ament_python
packages install their executables to ``lib/<package>`` (where ``ros2 run``
looks), ship the ament resource marker, and keep a ``test/`` folder.
"""

import configparser
from pathlib import Path

from catkin_pkg.package import parse_package
import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p.parent for p in (REPO / 'src').glob('*/package.xml'))
PYTHON_PACKAGES = [p for p in PACKAGES if (p / 'setup.py').exists()]


def test_expected_packages_exist():
    names = {p.name for p in PACKAGES}
    assert {'velcro_msgs', 'velcro_estimator', 'velcro_controller', 'velcro_sim'} <= names


@pytest.mark.parametrize('package_dir', PACKAGES, ids=lambda p: p.name)
def test_package_xml_is_valid_format_3(package_dir):
    package = parse_package(str(package_dir))
    package.validate()
    assert package.package_format == 3
    assert package.name == package_dir.name
    assert package.get_build_type() in ('ament_cmake', 'ament_python')
    assert package.licenses and package.maintainers
    assert (package_dir / 'test').is_dir()


@pytest.mark.parametrize('package_dir', PYTHON_PACKAGES, ids=lambda p: p.name)
def test_python_package_installs_where_ros2_run_looks(package_dir):
    name = package_dir.name
    config = configparser.ConfigParser()
    config.read(package_dir / 'setup.cfg')
    assert config['develop']['script_dir'] == f'$base/lib/{name}'
    assert config['install']['install_scripts'] == f'$base/lib/{name}'
    assert (package_dir / 'resource' / name).is_file()
    assert (package_dir / name / '__init__.py').is_file()
    assert parse_package(str(package_dir)).get_build_type() == 'ament_python'


def test_interface_package_generates_interfaces():
    cmake = (REPO / 'src' / 'velcro_msgs' / 'CMakeLists.txt').read_text()
    declared = {line.strip().strip('"') for line in cmake.splitlines()
                if line.strip().startswith('"') and line.strip().endswith(('.msg"', '.action"'))}
    root = REPO / 'src' / 'velcro_msgs'
    on_disk = {str(p.relative_to(root)) for p in root.glob('*/*')
               if p.suffix in ('.msg', '.action')}
    assert declared == on_disk


ROS_MODULES = ('rclpy', 'velcro_msgs')


def _imports(path: Path) -> set:
    import ast

    tree = ast.parse(path.read_text(encoding='utf-8'), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split('.')[0])
    return names


def test_only_node_modules_import_rclpy_or_velcro_msgs():
    """The cores stay ROS-free: only ``*_node.py`` modules import rclpy or velcro_msgs."""
    offenders = []
    for package_dir in PYTHON_PACKAGES:
        for path in (package_dir / package_dir.name).rglob('*.py'):
            if path.name.endswith('_node.py'):
                continue
            found = _imports(path) & set(ROS_MODULES)
            if found:
                offenders.append(f'{path.relative_to(REPO)} imports {sorted(found)}')
    assert not offenders, offenders


def test_every_node_module_is_an_executable():
    """Each ``*_node.py`` with a ``main`` is a console script (so ``ros2 run`` finds it)."""
    for package_dir in PYTHON_PACKAGES:
        setup_py = (package_dir / 'setup.py').read_text(encoding='utf-8')
        for path in (package_dir / package_dir.name).glob('*_node.py'):
            if '\ndef main(' not in path.read_text(encoding='utf-8'):
                continue
            module = f'{package_dir.name}.{path.stem}:main'
            assert f"'{path.stem} = {module}'" in setup_py, f'{path.stem} not in {package_dir}'
