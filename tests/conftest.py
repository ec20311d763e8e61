from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
EXAMPLES = ROOT / "examples"

# Eq. 19 of the FTS paper as an fts3 plant in SI (output m)
FTS_PLANT = {
    "schema": "fts.plant/1",
    "units": {"input": "V", "output": "m"},
    "model": {"structure": "fts3",
              "params": {"gain": 1.1013e-6, "f0_hz": 3215.0, "zeta": 0.008, "tau_s": 1.5e-4}},
}


@dataclass
class Run:
    code: int
    stdout: str
    stderr: str


def run_fts(*args: str, cwd: Path | None = None, env: dict[str, str] | None = None) -> Run:
    """Run the real CLI in a subprocess; stdout, stderr and exit code kept apart."""
    full_env = {**os.environ, "NO_COLOR": "1", "COLUMNS": "120", **(env or {})}
    proc = subprocess.run([sys.executable, "-m", "fts_tool", *args], capture_output=True,
                          text=True, cwd=cwd, env=full_env, timeout=300)
    return Run(proc.returncode, proc.stdout, proc.stderr)


@pytest.fixture
def fts_plant_file(tmp_path: Path) -> Path:
    p = tmp_path / "plant.json"
    p.write_text(json.dumps(FTS_PLANT))
    return p


def write_json(path: Path, data: object) -> Path:
    path.write_text(json.dumps(data))
    return path
