"""`python -m mitotiani` is the `mitotiani` command line."""
import subprocess
import sys

from mitotiani import __version__


def test_python_m_mitotiani_runs_the_command_line():
    out = subprocess.run([sys.executable, "-m", "mitotiani", "--version"],
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"mitotiani {__version__}"


def test_python_m_mitotiani_without_a_command_prints_help_and_fails():
    out = subprocess.run([sys.executable, "-m", "mitotiani"], capture_output=True, text=True)
    assert out.returncode == 2
    assert "COMMAND" in out.stdout


def test_importing_the_main_module_runs_nothing():
    # pkgutil-style listing of the package imports every module; that must not exit
    import mitotiani.__main__  # noqa: F401
