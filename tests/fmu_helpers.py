"""Building the test FMUs of tests/fmus/ (C sources written for these tests) into .fmu files.

The C code is compiled with the system C compiler against the FMI headers fmpy ships
(found from ``fmpy.__file__``; never copied), and zipped with its modelDescription.xml.

Tests import it as ``tests.fmu_helpers`` (tests/ is a package); benchmarks/bench_fmu_overhead.py
puts tests/ on sys.path and imports it as ``fmu_helpers``, so it stays here and imports
nothing of the test suite.
"""
from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy

SOURCES = Path(__file__).parent / "fmus"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"


def compiler() -> str | None:
    """The system C compiler, or None if there is none."""
    return shutil.which("cc") or shutil.which("gcc")


def compile_binary(model: str, folder: Path) -> Path:
    """Compile tests/fmus/<model>.c into <folder>/<model>.so."""
    library = folder / f"{model}.so"
    command = [compiler(), "-shared", "-fPIC", "-fvisibility=hidden", "-O2", "-Wall",
               "-Wno-unused-function", "-Wno-unused-parameter", f"-I{FMI_HEADERS}",
               f"-I{SOURCES}", str(SOURCES / f"{model}.c"), "-o", str(library), "-lm"]
    subprocess.run(command, check=True, capture_output=True, text=True)
    return library


def zip_fmu(target: Path, xml: str, binaries: dict[str, Path]) -> Path:
    """Write an FMU: modelDescription.xml plus ``{zip path: file}`` binaries."""
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("modelDescription.xml", xml)
        for name, path in binaries.items():
            archive.write(path, name)
    return target


def build_fmu(model: str, folder: Path, xml: str | None = None,
              platform: str = "linux64", name: str | None = None) -> Path:
    """Build tests/fmus/<model>.c with its XML (or ``xml``) into <folder>/<name>.fmu."""
    folder.mkdir(parents=True, exist_ok=True)
    library = folder / f"{model}.so"
    if not library.exists():
        compile_binary(model, folder)
    text = xml if xml is not None else (SOURCES / f"{model}.xml").read_text()
    return zip_fmu(folder / f"{name or model}.fmu", text,
                   {f"binaries/{platform}/{model}.so": library})


def model_xml(model: str) -> str:
    return (SOURCES / f"{model}.xml").read_text()


def load_written(folder: Path, text: str, name: str = "d.yaml"):
    """Write diagram ``text`` to ``folder/name`` and load it (FMU paths relative to it)."""
    import cosim
    path = folder / name
    path.write_text(text)
    return cosim.load(path)


def build_fmus(folder: Path, *models: str, platform: str = "linux64") -> Path:
    """Build several test FMUs of tests/fmus/ into ``folder``; return the folder."""
    for model in models:
        build_fmu(model, folder, platform=platform)
    return folder
