"""The build configuration installs every package of the tree under the one import root."""
import tomllib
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
