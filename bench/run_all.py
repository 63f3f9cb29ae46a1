"""`make bench`: every benchmark in bench/, each printing its ratio against a named baseline."""

import runpy
import sys
from pathlib import Path

BENCHES = ["sparql_engine.py", "ingest.py", "rules.py", "server_load.py", "rcc8.py", "synthetic.py", "preprocess.py",
           "extract.py", "real_scans.py", "kinds.py", "damage.py", "planning.py", "page.py", "gis.py"]

if __name__ == "__main__":
    here = Path(__file__).parent
    for name in BENCHES:
        print(f"== bench/{name}")
        sys.argv = [name]
        runpy.run_path(str(here / name), run_name="__main__")
        print()
