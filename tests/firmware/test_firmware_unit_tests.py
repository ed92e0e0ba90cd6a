"""The C++ unit tests of the firmware core (GoogleTest, registered with ctest)."""
import subprocess


def test_core_unit_tests_pass(cmake_build_dir):
    proc = subprocess.run(["ctest", "--output-on-failure", "-j2"], cwd=cmake_build_dir,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-6000:]
    # Every area the issue names has its test binary.
    for name in ("test_quadrature", "test_speed_estimator", "test_pid", "test_setpoint_shaper",
                 "test_periodic_task", "test_drive", "test_command_link"):
        assert name in proc.stdout, f"{name} did not run"
