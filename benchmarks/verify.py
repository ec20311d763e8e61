"""`fts verify` performance (issue #5 budget: default <= 5 s wall; --monte-carlo 500 <= 30 s).

Default = margins + bandwidth + 3 configurations x 1 scenario of 50 ms at 50 kHz with
hysteresis. Run: python benchmarks/verify.py [samples]
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PLANT = ROOT / "examples" / "fts_zhu2019" / "plant.json"


def timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 500
    fts = [sys.executable, "-m", "fts_tool"]
    with tempfile.TemporaryDirectory() as tmp:
        ctrl = Path(tmp) / "c.json"
        subprocess.run([*fts, "tune", str(PLANT), "-q", "-o", str(ctrl)], check=True)
        base = [*fts, "verify", str(PLANT), str(ctrl), "-q", "-o", str(Path(tmp) / "r.json")]
        t_default = timed(base)
        t_mc = timed([*base, "--monte-carlo", str(n)])
    print(f"fts verify (default)          : {t_default:6.2f} s (budget 5 s)")
    print(f"fts verify --monte-carlo {n:<5}: {t_mc:6.2f} s (budget 30 s)")


if __name__ == "__main__":
    main()
