"""The harness exposes the SIL library's C ABI (firmware/targets/sil/mitotiani_sil.h) with the
prefix mt_pil_, so the world drives either one unchanged: every SIL function has its PIL twin
with the same parameters (create takes the ELF path first)."""
import re
import shutil
import subprocess

import pytest

from mitotiani.firmware.build import firmware_dir
from mitotiani_sim.pil.build import HARNESS_SOURCE, build_harness


def _functions(text: str, api: str, prefix: str) -> dict[str, str]:
    sigs = {}
    for m in re.finditer(api + r"\s+([\w\s\*]+?)\b(" + prefix + r"\w+)\s*\(([^)]*)\)", text):
        params = re.sub(r"\s+", " ", m.group(3)).strip()
        sigs[m.group(2)[len(prefix):]] = re.sub(r"\bmt_(sil|pil)\b", "handle", params)
    return sigs


def _types(params: str) -> list[str]:
    """Parameter types without names: 'const handle* s, uint8_t id' -> ['const handle*', 'uint8_t']."""
    if params in ("", "void"):
        return []
    return [re.sub(r"\s*\b\w+$", "", p.strip()).replace(" *", "*").strip() for p in params.split(",")]


def test_every_sil_function_has_a_pil_twin_with_the_same_parameters():
    sil = _functions((firmware_dir() / "targets" / "sil" / "mitotiani_sil.h").read_text(), "MT_SIL_API", "mt_sil_")
    pil = _functions(HARNESS_SOURCE.read_text(), "MT_PIL_API", "mt_pil_")
    assert sil, "no MT_SIL_API functions found in mitotiani_sil.h"
    missing = sorted(set(sil) - set(pil))
    assert not missing, f"PIL harness lacks mt_pil_{missing}"
    for name, params in sil.items():
        want = _types(params)
        got = _types(pil[name])
        if name.startswith("create"):  # create, create_with_key
            assert got[0] == "const char*"               # the ELF image to load
            got = got[1:]
        assert [t.replace("mt_sil_edge", "edge") for t in want] == \
               [t.replace("mt_pil_edge", "edge") for t in got], name


@pytest.mark.skipif(not shutil.which("nm"), reason="binutils nm not installed")
def test_the_library_exports_them():
    out = subprocess.run(["nm", "-D", "--defined-only", str(build_harness())], capture_output=True,
                         text=True, check=True).stdout
    exported = set(re.findall(r"\bT (mt_pil_\w+)", out))
    sil = _functions((firmware_dir() / "targets" / "sil" / "mitotiani_sil.h").read_text(), "MT_SIL_API", "mt_sil_")
    assert {f"mt_pil_{n}" for n in sil} <= exported
    assert all(name.startswith("mt_pil_") for name in exported)   # nothing else leaks out


def _struct_fields(text: str, name: str) -> list[str]:
    m = re.search(r"typedef struct\s*\{([^}]*)\}\s*" + name + r"\s*;", text)
    assert m, f"{name} not found"
    return [re.sub(r"\s+", " ", f).strip() for f in m.group(1).split(";") if f.strip()]


def test_the_edge_record_has_the_sil_layout():
    sil = _struct_fields((firmware_dir() / "targets" / "sil" / "mitotiani_sil.h").read_text(), "mt_sil_edge")
    pil = _struct_fields(HARNESS_SOURCE.read_text(), "mt_pil_edge")
    assert sil == pil
