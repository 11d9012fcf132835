"""The cores (`src/controller`, `src/plant`) import nothing from the FMI layer: the `etsmc`
crate has no FMI feature and depends, even for its tests, on neither the export layer nor
fmi-sys (whose bindgen build needs libclang); the byte codec of serialized states is its own
crate. The FMUs' model crates (`fmus/<id>/model`) are where the layer comes in."""
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _tree(package: str) -> set[str]:
    out = subprocess.run(["cargo", "tree", "-p", package, "-e", "normal,build,dev",
                          "--prefix", "none", "--offline"],
                         cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return {line.split()[0] for line in out.splitlines() if line.strip()}


def test_core_builds_without_the_fmi_layer():
    core = _tree("etsmc")
    assert "state-codec" in core
    assert not {name for name in core if name.startswith("fmi")}, core
    assert not core & {"bindgen", "clang-sys"}, core
    assert "fmi-sys" in _tree("etsmc-model")


def test_core_has_no_features():
    manifest = (ROOT / "Cargo.toml").read_text()
    package = manifest.split("[package]", 1)[1]
    assert "[features]" not in package
