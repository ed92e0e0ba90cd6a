"""`mitotiani sim --backend pil`: the paper's formation (4 robots, fully connected) with every
robot an emulated AVR gives the same formation error as the SIL library (about 30 s: the
four emulated MCUs run at about real time here)."""
import csv

import pytest

from mitotiani.cli.main import main


def formation_error(out) -> dict[str, float]:
    with open(out / "table.csv", newline="") as f:
        return {row["run"]: float(row["formation_m"]) for row in csv.DictReader(f)}


@pytest.fixture(scope="module")
def errors(tmp_path_factory):
    result = {}
    for backend in ("sil", "pil"):
        out = tmp_path_factory.mktemp(backend)
        assert main(["sim", "--backend", backend, "--fast", "--duration", "20", "--seeds", "1",
                     "--only", "full",
                     "--out", str(out), "--quiet"]) == 0
        result[backend] = formation_error(out)
    return result


def test_pil_tracks_the_formation_like_sil(errors):
    sil, pil = errors["sil"]["full"], errors["pil"]["full"]
    assert 0 < sil < 0.5                                 # it did converge towards the formation
    # Same firmware and plant; PIL differs only in timing (bytes paced at the baud, the
    # duty quantised to Timer1's 1/400 steps). Measured on the same seed: 77.2 mm (SIL) vs
    # 79.0 mm (PIL), 2.3 % apart, most of it from the convergence stage; 3 % leaves room
    # for scheduling noise in the emulated UART timing without hiding a real divergence
    # (a robot that stops or lags is tens of mm off).
    assert abs(pil - sil) < 0.001 + 0.03 * sil
