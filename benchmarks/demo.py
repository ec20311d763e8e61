"""`fts demo` wall time (issue #8 budget: <= 60 s on this machine).

Run: python benchmarks/demo.py
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "fts_tool", "demo", "--out", tmp, "-q"],
                       check=True)
        print(f"fts demo               : {time.perf_counter() - t0:6.1f} s (budget 60 s)")


if __name__ == "__main__":
    main()
