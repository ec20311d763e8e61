"""Run every benchmark and print one table of the figures the issues ask for.

Run: python benchmarks/run_all.py [--big]   (--big adds the 10 M-sample identify run)
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = [("cli_startup.py", []), ("tune_pid.py", []), ("verify.py", ["500"]),
           ("demo.py", []), ("fe_check.py", []),
           ("identify.py", ["--big"] if "--big" in sys.argv else []), ("mechanism.py", []),
           ("repetitive.py", [])]


def main() -> None:
    rows: list[tuple[str, str]] = []
    for script, args in SCRIPTS:
        proc = subprocess.run([sys.executable, str(HERE / script), *args], capture_output=True,
                              text=True)
        if proc.returncode != 0:
            rows.append((script, f"FAILED: {proc.stderr.strip().splitlines()[-1:]}"))
            continue
        for line in proc.stdout.splitlines():
            if ":" in line:
                key, value = line.split(":", 1)
                rows.append((f"{script.removesuffix('.py')}: {key.strip()}",
                             re.sub(r"\s+", " ", value.strip())))
    width = max(len(k) for k, _ in rows)
    print(f"{'figure':<{width}}  value")
    print("-" * (width + 40))
    for k, v in rows:
        print(f"{k:<{width}}  {v}")


if __name__ == "__main__":
    main()
