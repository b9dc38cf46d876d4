"""The four packages import as regular packages from anywhere (not only from the checkout)."""

import subprocess
import sys


def test_packages_import_from_another_folder(tmp_path):
    code = (
        "import cpn, analysis, robot, models, models.classic, models.controller; "
        "assert robot.__file__ and hasattr(robot, 'hp6'); "
        "assert cpn.__file__ and hasattr(cpn, 'Net'); "
        "assert hasattr(analysis, 'state_space'); print('ok')"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_console_script_version():
    from analysis.cli import main

    try:
        main(["--version"])
    except SystemExit as e:
        assert e.code == 0
