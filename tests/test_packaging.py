"""The build configuration installs every package of the tree under the one import root."""
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROOTS = {"triadcal": "triadcal", "app": "triadcal.app", "plugins": "triadcal.plugins",
         "estimator": "triadcal.estimator", "resources": "triadcal.resources"}


def test_every_package_folder_is_listed_under_triadcal():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    in_tree = {".".join([ROOTS[init.relative_to(ROOT).parts[0]], *init.relative_to(ROOT).parts[1:-1]])
               for folder in ROOTS for init in (ROOT / folder).rglob("__init__.py")}
    assert set(config["packages"]) == in_tree
    assert {value: key for key, value in config["package-dir"].items()} == {f: ROOTS[f] for f in ROOTS}


def test_every_resource_file_is_package_data():
    # A resource folder moved or added without its glob would be missing from the wheel.
    globs = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    patterns = [Path(g) for g in globs["triadcal.resources"]]
    files = [p.relative_to(ROOT / "resources") for p in (ROOT / "resources").rglob("*")
             if p.is_file() and p.suffix not in (".py", ".pyc")]
    unlisted = [str(f) for f in files if not any(len(f.parts) == len(g.parts) and f.match(str(g)) for g in patterns)]
    assert files and not unlisted


def test_the_wheel_holds_every_file_of_the_tree_and_builds_without_warnings(tmp_path):
    # Built from a copy, so that the build's own folders never appear in the checkout, and as
    # `python -m build` does by default: the sdist first, the wheel from it (both must carry the files).
    src = tmp_path / "src"
    skip = shutil.ignore_patterns("__pycache__", "*.pyc")
    for folder in ROOTS:
        shutil.copytree(ROOT / folder, src / folder, ignore=skip)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    build = subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(tmp_path / "dist"),
                            str(src)], capture_output=True, text=True, check=False)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    # build logs the backend's warnings (setuptools' boxed ones among them) on lines of their own.
    warnings = [line for line in (build.stdout + build.stderr).splitlines() if line.startswith("WARNING")]
    assert not warnings

    expected = {"/".join([*ROOTS[p.relative_to(src).parts[0]].split("."), *p.relative_to(src).parts[1:]])
                for folder in ROOTS for p in (src / folder).rglob("*") if p.is_file()}
    (wheel,) = (tmp_path / "dist").glob("triadcal-*.whl")
    shipped = {name for name in zipfile.ZipFile(wheel).namelist() if not name.split("/")[0].endswith(".dist-info")}
    assert "triadcal/resources/eds/cia402_drive.eds" in expected
    assert shipped == expected
