"""scripts/find-libclang finds exactly the libraries bindgen (clang-sys) loads.

The machine image ships libclang-cpp.so.14 (the C++ library), which bindgen does not load;
the first setup matched it and never installed libclang-dev.
"""
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIND = ROOT / "scripts" / "find-libclang"
ELF64 = Path("/bin/true")  # any 64-bit ELF file stands in for a shared library


def find(*dirs, env=None):
    e = {k: v for k, v in os.environ.items() if k not in ("LIBCLANG_PATH",)}
    e.update(env or {})
    return subprocess.run([str(FIND), *map(str, dirs)], capture_output=True, text=True, env=e)


def put(d: Path, name: str, elf=True) -> Path:
    d.mkdir(parents=True, exist_ok=True)
    p = d / name
    if elf:
        shutil.copy(ELF64, p)
    else:
        p.write_text("not a library\n")
    return p


def test_libclang_cpp_alone_is_not_libclang(tmp_path):
    put(tmp_path, "libclang-cpp.so.14")
    r = find(tmp_path)
    assert r.returncode == 1 and r.stdout == ""


@pytest.mark.parametrize("name", ["libclang.so", "libclang.so.1", "libclang-14.so", "libclang-14.so.1"])
def test_each_name_bindgen_loads_is_found(tmp_path, name):
    put(tmp_path, "libclang-cpp.so.14")
    p = put(tmp_path, name)
    r = find(tmp_path)
    assert r.returncode == 0 and r.stdout.strip() == str(p)


def test_a_file_that_is_not_elf64_is_refused(tmp_path):
    put(tmp_path, "libclang.so.1", elf=False)
    assert find(tmp_path).returncode == 1


def test_libclang_path_is_the_only_place_searched(tmp_path):
    good, empty = tmp_path / "good", tmp_path / "empty"
    p = put(good, "libclang.so.1")
    empty.mkdir()
    assert find(env={"LIBCLANG_PATH": str(good)}).stdout.strip() == str(p)
    assert find(env={"LIBCLANG_PATH": str(p)}).stdout.strip() == str(p)
    assert find(env={"LIBCLANG_PATH": str(empty)}).returncode == 1
