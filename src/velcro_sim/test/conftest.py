"""Make the test helpers importable (pytest runs with --import-mode=importlib)."""

from pathlib import Path
import sys

HERE = str(Path(__file__).resolve().parent)
if HERE not in sys.path:
    sys.path.insert(0, HERE)
