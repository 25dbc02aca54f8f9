# Copyright 2026 Velcro peeling maintainers. Licensed under the Apache License 2.0.
"""
Start and stop the node graph as separate processes, as ``ros2 run`` would.

The four nodes are the package executables under ``<prefix>/lib/<package>/``
(found through ``AMENT_PREFIX_PATH``), each started with the parameter files
of ``config/`` (``geometry.yaml`` for every node, then its own) and
``--ros-args`` overrides.  Every process runs in its own session so it can be
stopped as a group by its pid: SIGINT (rclpy shuts down cleanly), then
SIGTERM, then SIGKILL, each with a bounded wait.  Logs go to files.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import signal
import subprocess
import time
from typing import Dict, Iterable, List, Mapping, Optional, Sequence

#: node key -> (package, executable, own parameter file, node name)
NODES = {
    'sim': ('velcro_sim', 'sim_node', 'sim.yaml', 'velcro_sim'),
    'force_loop': ('velcro_controller', 'force_loop_node', 'force_loop.yaml',
                   'velcro_force_loop'),
    'estimator': ('velcro_estimator', 'estimator_node', 'estimator.yaml', 'velcro_estimator'),
    'planner': ('velcro_controller', 'planner_node', 'planner.yaml', 'velcro_planner'),
}
GEOMETRY_FILE = 'geometry.yaml'


def executable(package: str, name: str) -> Path:
    """Return ``<prefix>/lib/<package>/<name>`` of the first prefix that has it."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in prefixes:
        path = Path(prefix) / 'lib' / package / name
        if path.is_file() and os.access(path, os.X_OK):
            return path
    raise FileNotFoundError(
        f'no executable {package}/{name} under AMENT_PREFIX_PATH ({prefixes or "empty"}); '
        'is the workspace built and sourced (./velcro setup)?')


def config_dir() -> Path:
    """Return the folder of the parameter files: $VELCRO_CONFIG_DIR, ./config, or the install."""
    candidates = []
    if os.environ.get('VELCRO_CONFIG_DIR'):
        candidates.append(Path(os.environ['VELCRO_CONFIG_DIR']))
    candidates.append(Path.cwd() / 'config')
    candidates.append(Path(__file__).resolve().parents[3] / 'config')
    for candidate in candidates:
        if (candidate / GEOMETRY_FILE).is_file():
            return candidate
    raise FileNotFoundError(f'no {GEOMETRY_FILE} in {[str(c) for c in candidates]}; set '
                            'VELCRO_CONFIG_DIR to the repository config/ folder')


def _param_value(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(_param_value(v) for v in value) + ']'
    if isinstance(value, str):
        return value if value else "''"
    return repr(value)


def ros_args(param_files: Iterable[Path], params: Mapping[str, object] = (),
             remaps: Mapping[str, str] = ()) -> List[str]:
    """Return ``--ros-args`` with parameter files, ``-p`` overrides and ``-r`` remaps."""
    args = ['--ros-args']
    for path in param_files:
        args += ['--params-file', str(path)]
    for name, value in dict(params).items():
        args += ['-p', f'{name}:={_param_value(value)}']
    for old, new in dict(remaps).items():
        args += ['-r', f'{old}:={new}']
    return args


#: The nodes' exit codes after a stop (< 0: killed by Graph.stop's signal), in the log folder.
EXIT_CODES_FILE = 'exit_codes.json'


class Graph:
    """A set of node processes started together and stopped by pid (a context manager)."""

    def __init__(self, log_dir: Path, extra_param_files: Sequence[Path] = (),
                 env: Optional[Mapping[str, str]] = None) -> None:
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.extra = [Path(p) for p in extra_param_files]
        self.env = dict(os.environ if env is None else env)
        self.processes: Dict[str, subprocess.Popen] = {}
        self.exit_codes: Dict[str, int] = {}      # by node, once stopped
        self._logs = []

    def start(self, key: str, params: Mapping[str, object] = (),
              remaps: Mapping[str, str] = ()) -> subprocess.Popen:
        """Start node ``key`` of :data:`NODES` with the config files and overrides."""
        package, name, own, node_name = NODES[key]
        folder = config_dir()
        files = [folder / GEOMETRY_FILE, folder / own] + self.extra
        if params:
            # A node's own section outranks `-p` (a wildcard override in rcl), so the
            # overrides go into a last file under the node's name.
            files.append(self._overrides_file(key, node_name, params))
        command = [str(executable(package, name))] + ros_args(files, (), remaps)
        return self.start_command(key, command)

    def _overrides_file(self, key: str, node_name: str, params: Mapping[str, object]) -> Path:
        import yaml

        path = self.log_dir / f'{key}.overrides.yaml'
        with open(path, 'w', encoding='utf-8') as stream:
            yaml.safe_dump({node_name: {'ros__parameters': dict(params)}}, stream)
        return path

    def start_command(self, key: str, command: Sequence[str]) -> subprocess.Popen:
        """Start any command as a member of the graph (logs to ``<log_dir>/<key>.log``)."""
        log = open(self.log_dir / f'{key}.log', 'w', encoding='utf-8')
        self._logs.append(log)
        process = subprocess.Popen(list(command), stdout=log, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, env=self.env,
                                   start_new_session=True)
        self.processes[key] = process
        return process

    def check(self) -> None:
        """Raise RuntimeError naming the nodes that exited, with the end of their logs."""
        dead = {k: p.returncode for k, p in self.processes.items() if p.poll() is not None}
        if dead:
            details = '; '.join(f'{k} exited with {rc}: {self.tail(k)}' for k, rc in dead.items())
            raise RuntimeError(f'node(s) stopped: {details}')

    def tail(self, key: str, lines: int = 8) -> str:
        """Return the last lines of a node's log."""
        path = self.log_dir / f'{key}.log'
        try:
            return ' | '.join(path.read_text(encoding='utf-8').splitlines()[-lines:])
        except OSError:
            return ''

    def stop(self, timeout: float = 5.0) -> Dict[str, int]:
        """Stop every process by its pid (SIGINT, SIGTERM, SIGKILL); return the exit codes."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            alive = [p for p in self.processes.values() if p.poll() is None]
            if not alive:
                break
            for process in alive:
                try:
                    os.killpg(process.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + timeout
            for process in alive:
                try:
                    process.wait(max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
        for log in self._logs:
            log.close()
        self._logs = []
        codes = {k: p.returncode for k, p in self.processes.items()}
        # Also on disk, for a run that ends on an exception (Ctrl-C).
        (self.log_dir / EXIT_CODES_FILE).write_text(json.dumps(codes), encoding='utf-8')
        return codes

    def __enter__(self) -> 'Graph':
        return self

    def __exit__(self, *exc) -> None:
        self.exit_codes = self.stop()
