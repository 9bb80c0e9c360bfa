"""One class, one identity: the checkout's folders import only under triadcal, never by their bare names."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("folder", ["estimator", "app", "plugins", "resources"])
def test_a_folder_imported_by_its_bare_name_from_the_checkout_fails_naming_the_right_one(folder):
    done = subprocess.run([sys.executable, "-c", f"import {folder}"], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode != 0
    assert f"ImportError: import triadcal.{folder}, not {folder}" in done.stderr.strip().splitlines()[-1]


def test_the_installed_names_import_from_the_checkout_too():
    code = "import triadcal.estimator.results, triadcal.app.cli, triadcal.plugins.api, triadcal.resources"
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT).returncode == 0
