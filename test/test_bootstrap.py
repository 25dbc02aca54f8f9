"""
The bootstrap (``./velcro bootstrap``) fails clearly and recovers by itself.

Each case runs the real script in a subprocess against a venv in a temporary
folder. No network is used: the "registry" is either an address nothing
listens on (127.0.0.1 port 9) or a local folder holding a tiny wheel built
here, so that the recovery run is fast and offline.
"""

import base64
import hashlib
import os
from pathlib import Path
import subprocess
import sys
import zipfile

import pytest

REPO = Path(__file__).resolve().parents[1]
VELCRO = REPO / 'velcro'


def _record_line(name: str, data: bytes) -> str:
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b'=').decode()
    return f'{name},sha256={digest},{len(data)}'


def make_wheel(folder: Path, name: str = 'velcro_dummy', version: str = '1.0') -> Path:
    """Write a minimal pure-Python wheel (PEP 427) and return its path."""
    dist = f'{name}-{version}.dist-info'
    files = {
        f'{name}.py': b'VALUE = 42\n',
        f'{dist}/METADATA': f'Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n'.encode(),
        f'{dist}/WHEEL': b'Wheel-Version: 1.0\nGenerator: test\nRoot-Is-Purelib: true\n'
                         b'Tag: py3-none-any\n',
    }
    record = [_record_line(n, d) for n, d in files.items()] + [f'{dist}/RECORD,,']
    files[f'{dist}/RECORD'] = ('\n'.join(record) + '\n').encode()
    path = folder / f'{name}-{version}-py3-none-any.whl'
    with zipfile.ZipFile(path, 'w') as archive:
        for n, d in files.items():
            archive.writestr(n, d)
    return path


@pytest.fixture
def sandbox(tmp_path):
    wheels = tmp_path / 'wheels'
    wheels.mkdir()
    make_wheel(wheels)
    requirements = tmp_path / 'requirements.txt'
    requirements.write_text('velcro_dummy==1.0\n')
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(('PIP_', 'VIRTUAL_ENV', 'VELCRO_', 'PYTHON'))}
    env.update(VELCRO_VENV=str(tmp_path / 'venv'), VELCRO_REQUIREMENTS=str(requirements),
               VELCRO_PYTHON=sys.executable if 'venv' not in sys.prefix else _base_python(),
               PIP_DISABLE_PIP_VERSION_CHECK='1')
    return tmp_path, wheels, env


def _base_python() -> str:
    return str(Path(sys.base_prefix) / 'bin' / ('python%d.%d' % sys.version_info[:2]))


def run(env, *extra, **overrides):
    env = dict(env, **overrides)
    proc = subprocess.run([str(VELCRO), 'bootstrap', *extra], env=env, cwd=REPO,
                          capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout + proc.stderr


OFFLINE = {'PIP_INDEX_URL': 'http://127.0.0.1:9/simple', 'PIP_RETRIES': '0',
           'PIP_TIMEOUT': '2'}


def local_index(wheels: Path):
    return {'PIP_NO_INDEX': '1', 'PIP_FIND_LINKS': str(wheels)}


def test_unsupported_python_is_named(sandbox, tmp_path):
    _, _, env = sandbox
    fake = tmp_path / 'python3.8'
    fake.write_text('#!/bin/sh\necho 3.8\n')
    fake.chmod(0o755)
    rc, out = run(env, VELCRO_PYTHON=str(fake))
    assert rc != 0
    assert 'Python 3.8' in out and 'not supported' in out and 'VELCRO_PYTHON' in out
    assert not (tmp_path / 'venv').exists()


def test_missing_python_is_named(sandbox):
    _, _, env = sandbox
    rc, out = run(env, VELCRO_PYTHON='/nonexistent/python3')
    assert rc != 0 and "'/nonexistent/python3' not found" in out


def test_no_registry_then_recovery(sandbox):
    tmp_path, wheels, env = sandbox
    rc, out = run(env, **OFFLINE)
    assert rc != 0
    assert 'could not reach the package index' in out and '127.0.0.1:9' in out
    # The cause is fixed (a reachable index): the next run just works.
    rc, out = run(env, **local_index(wheels))
    assert rc == 0, out
    python = tmp_path / 'venv' / 'bin' / 'python'
    check = 'import velcro_dummy; assert velcro_dummy.VALUE == 42'
    assert subprocess.run([str(python), '-c', check], env=env).returncode == 0
    # Idempotent: nothing to install the second time, even with no registry at all.
    rc, out = run(env, **OFFLINE)
    assert rc == 0 and 'venv up to date' in out, out


def test_half_built_venv_is_rebuilt(sandbox):
    tmp_path, wheels, env = sandbox
    venv = tmp_path / 'venv'
    venv.mkdir()
    (venv / 'pyvenv.cfg').write_text('home = /nowhere\n')   # interrupted `python -m venv`
    rc, out = run(env, **local_index(wheels))
    assert rc == 0, out
    assert 'broken' in out and 'recreating' in out
    assert (venv / 'bin' / 'python').exists()


def test_unknown_package_is_named(sandbox):
    tmp_path, wheels, env = sandbox
    requirements = tmp_path / 'missing.txt'
    requirements.write_text('velcro_dummy==9.9\n')
    rc, out = run(env, VELCRO_REQUIREMENTS=str(requirements), **local_index(wheels))
    assert rc != 0 and 'not available' in out and 'velcro_dummy==9.9' in out
    rc, out = run(env, **local_index(wheels))
    assert rc == 0, out


def test_foreign_folder_is_not_deleted(sandbox):
    tmp_path, _, env = sandbox
    venv = tmp_path / 'venv'
    venv.mkdir()
    (venv / 'precious.txt').write_text('keep me')
    rc, out = run(env)
    assert rc != 0 and 'is not a virtual environment' in out
    assert (venv / 'precious.txt').read_text() == 'keep me'
