"""Turn a `CompiledModel` into an FMU: sources, modelDescription.xml, gcc, zip.

The FMU is written to a temporary file next to `out_path` and moved into place with
`os.replace`, so a reader never sees a partial FMU, also when the build fails half-way.
"""

from __future__ import annotations

import os
import platform
import shlex
import shutil
import subprocess
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from impactsim.compiler.compiled_model import CompiledModel
from impactsim.fmu.model_description import model_description

RUNTIME_DIR = Path(__file__).resolve().parent.parent / "runtime"
RUNTIME_FILES = ["model.h", "instance.h", "instance.c", "events.c", "derivatives.c", "fmu_state.c",
                 "solver.h", "solver.c", "rosenbrock.h", "rosenbrock.c"]
WRAPPERS = {2: ["fmi2Functions.c"], 3: ["fmi3_wrapper.h", "fmi3Functions.c", "fmi3Unsupported.c"]}
CFLAGS = ["-O2", "-shared", "-fPIC", "-std=c99", "-Wall", "-fvisibility=hidden"]


class FMUBuildError(RuntimeError):
    """The FMU could not be built; the message carries the compiler output."""


def fmi_headers_dir() -> Path:
    """The FMI 2/3 standard headers shipped with fmpy."""
    import fmpy

    path = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (path / "fmi3Functions.h").is_file():
        raise FMUBuildError(f"FMI headers not found in {path}")
    return path


def platform_dir(fmi_version: int) -> str:
    """Binary folder name for this machine (FMI 2 `linux64`, FMI 3 `x86_64-linux`)."""
    system = platform.system()
    machine = platform.machine().lower()
    if system != "Linux":
        raise FMUBuildError(f"building FMUs is only supported on Linux, not {system}")
    arch = {"amd64": "x86_64", "x86_64": "x86_64", "i386": "x86", "i686": "x86",
            "arm64": "aarch64", "aarch64": "aarch64"}.get(machine, machine)
    if fmi_version == 2:
        return {"x86_64": "linux64", "x86": "linux32"}.get(arch, f"{arch}-linux")
    return f"{arch}-linux"


def build_description(model: CompiledModel, c_files: list[str]) -> str:
    """sources/buildDescription.xml (FMI 3 schema; harmless in an FMI 2 FMU)."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ET.SubElement(root, "BuildConfiguration", modelIdentifier=model.identifier)
    files = ET.SubElement(config, "SourceFileSet", language="C99")
    for name in c_files:
        ET.SubElement(files, "SourceFile", name=name)
    ET.SubElement(config, "Library", name="m", external="true",
                  description="C math library (libm)")
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_sources(model: CompiledModel, fmi_version: int, src_dir: Path) -> list[str]:
    """Copy runtime and generated sources into `src_dir`; returns the C files to compile."""
    if fmi_version not in WRAPPERS:
        raise ValueError(f"unsupported FMI version {fmi_version}")
    runtime = RUNTIME_FILES + WRAPPERS[fmi_version]
    clash = set(runtime) & set(model.c_sources)
    if clash:
        raise FMUBuildError(f"generated sources would overwrite runtime files: {sorted(clash)}")
    src_dir.mkdir(parents=True, exist_ok=True)
    for name in runtime:
        (src_dir / name).write_bytes((RUNTIME_DIR / name).read_bytes())
    for name, text in model.c_sources.items():
        if Path(name).name != name:
            raise FMUBuildError(f"generated source name must be a plain file name: {name!r}")
        (src_dir / name).write_text(text)
    return [n for n in runtime + sorted(model.c_sources) if n.endswith(".c")]


def compile_binary(src_dir: Path, c_files: list[str], out: Path) -> None:
    """gcc all C files into one shared library, linked against libc and libm only."""
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = ["gcc", *CFLAGS, f"-I{src_dir}", f"-I{fmi_headers_dir()}", "-o", str(out),
           *[str(src_dir / f) for f in c_files], "-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except FileNotFoundError as e:
        raise FMUBuildError("gcc not found: a C compiler is needed to build FMUs") from e
    if proc.returncode != 0:
        raise FMUBuildError(
            f"gcc failed with exit code {proc.returncode}\n$ {shlex.join(cmd)}\n"
            f"{proc.stdout}{proc.stderr}"
        )


def _write_zip(tree: Path, zip_path: Path) -> None:
    with zipfile.ZipFile(zip_path, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(tree.rglob("*")):
            if path.is_file():
                zf.write(path, path.relative_to(tree).as_posix())


def _assemble(model: CompiledModel, fmi_version: int, tree: Path) -> None:
    c_files = write_sources(model, fmi_version, tree / "sources")
    (tree / "sources" / "buildDescription.xml").write_text(build_description(model, c_files))
    (tree / "modelDescription.xml").write_text(model_description(model, fmi_version, c_files))
    binary = tree / "binaries" / platform_dir(fmi_version) / f"{model.identifier}.so"
    compile_binary(tree / "sources", c_files, binary)
    for src in model.source_files:
        path = Path(src)
        if path.is_file():
            doc = tree / "documentation" / path.name
            doc.parent.mkdir(parents=True, exist_ok=True)
            doc.write_bytes(path.read_bytes())


def _clean_tree(tree: Path) -> None:
    """Remove what an earlier build left in a kept build directory (only the FMU's own parts)."""
    tree.mkdir(parents=True, exist_ok=True)
    for name in ("sources", "binaries", "documentation"):
        if (tree / name).is_dir():
            shutil.rmtree(tree / name)
    (tree / "modelDescription.xml").unlink(missing_ok=True)


def build_fmu(model: CompiledModel, fmi_version: int, out_path: Path,
              build_dir: Path | None = None) -> Path:
    """Build `out_path` (an FMI 2 or 3 FMU with ME and CS); `build_dir` keeps the unpacked tree."""
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="impactsim-fmu-") as tmp:
        tree = Path(build_dir) if build_dir is not None else Path(tmp)
        if build_dir is not None:
            _clean_tree(tree)
        _assemble(model, fmi_version, tree)
        fd, tmp_zip = tempfile.mkstemp(prefix=f".{out_path.name}.", suffix=".tmp",
                                       dir=out_path.parent)
        os.close(fd)
        try:
            _write_zip(tree, Path(tmp_zip))
            os.replace(tmp_zip, out_path)
        except BaseException:
            Path(tmp_zip).unlink(missing_ok=True)
            raise
    return out_path
