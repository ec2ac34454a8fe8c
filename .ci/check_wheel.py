"""CI: the built wheel holds every module of the source tree (a regular `pip install .`, not only
the editable one the tests use).  Exit 1 naming what is missing."""

import pathlib
import subprocess
import sys
import tempfile
import zipfile

root = pathlib.Path(__file__).resolve().parents[1]
with tempfile.TemporaryDirectory() as out:
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", out, str(root)], check=True)
    wheel = next(pathlib.Path(out).glob("rodnlp-*.whl"))
    shipped = set(zipfile.ZipFile(wheel).namelist())
source = {p.relative_to(root).as_posix() for p in (root / "rodnlp").rglob("*.py")}
missing = sorted(source - shipped)
if missing:
    print(f"the wheel misses {len(missing)} module(s): {', '.join(missing[:10])}", file=sys.stderr)
    sys.exit(1)
print(f"wheel {wheel.name}: all {len(source)} modules")
