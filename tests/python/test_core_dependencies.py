"""The cores (`src/controller`, `src/plant`) import nothing from the FMI layer: the `etsmc`
crate without its default feature `fmi` depends on neither fmi2-export nor fmi-sys (whose
bindgen build needs libclang); the byte codec of serialized states is its own crate."""
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_core_builds_without_the_fmi_layer():
    def tree(*features):
        out = subprocess.run(["cargo", "tree", "-p", "etsmc", *features, "-e", "normal,build",
                              "--prefix", "none", "--offline"],
                             cwd=ROOT, check=True, capture_output=True, text=True).stdout
        return {line.split()[0] for line in out.splitlines() if line.strip()}
    core = tree("--no-default-features")
    assert "state-codec" in core
    assert not core & {"fmi2-export", "fmi-sys", "bindgen", "clang-sys"}, core
    assert {"fmi2-export", "fmi-sys"} <= tree()
