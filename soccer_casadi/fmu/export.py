"""Export the hybrid ball model as an FMU (FMI 2.0 or 3.0, model exchange and co-simulation).

CasADi generates the model functions as C (:mod:`soccer_casadi.fmu.model_code`);
the FMI wrapper written for this project (the C files in ``fmu/``) implements
the state machines, the events and the co-simulation solver. The FMU holds
the linux64 binary, ``modelDescription.xml`` and all C sources (with
``buildDescription.xml`` for FMI 3), so an importer can rebuild it anywhere,
and the scenario it was built from as ``resources/scenario.json`` (read by
:func:`scenario_of_fmu`, so ``soccer fmu check`` compares like with like).

Example
-------
>>> from soccer_casadi import Scenario
>>> build_fmu(Scenario(), 2, "SoccerBall2.fmu")          # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path

from soccer_casadi import __version__
from soccer_casadi.model import config
from soccer_casadi.fmu.model_code import code_digest, config_header, generate_c, model_functions
from soccer_casadi.fmu.variables import fmu_interface
from soccer_casadi.errors import BuildError, InputFileError
from soccer_casadi.fmu.xml import MODEL_NAME, build_description_fmi3, model_description_fmi2, model_description_fmi3
from soccer_casadi.model.automaton import HEADER_NAME, automaton_header
from soccer_casadi.model.casadi_lock import BUILD_LOCK
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.resources import resource_dir
from soccer_casadi.model.params import ParameterError, Scenario

FMI_VERSIONS = (2, 3)
#: The wrapper's own sources (in ``fmu/``), common to both versions, then per version with the
#: vendored FMI headers (apart, in ``fmu/include/``); the FMU's ``sources/`` holds them all in one folder.
COMMON_SOURCES = ("soccer_model.c", "soccer_model.h", "soccer_instance.c", "soccer_instance.h",
                  "soccer_solver.c", "soccer_solver.h", "soccer_events.c", "soccer_events.h")
VERSION_SOURCES = {
    2: ("soccer_fmi2.c", "include/fmi2Functions.h", "include/fmi2FunctionTypes.h", "include/fmi2TypesPlatform.h"),
    3: ("soccer_fmi3.c", "include/fmi3Functions.h", "include/fmi3FunctionTypes.h", "include/fmi3PlatformTypes.h"),
}
#: Binary folder inside the FMU for 64-bit Linux, by FMI version.
PLATFORM_FOLDER = {2: "linux64", 3: "x86_64-linux"}
#: Compiler flags: only the FMI functions are exported, so several FMUs load side by side.
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-DCASADI_SYMBOL_EXPORT=")
#: Where the FMU keeps the scenario it was built from, and what built it.
SCENARIO_RESOURCE = "resources/scenario.json"
BUILD_RESOURCE = "resources/build.json"


class FmuBuildError(BuildError):
    """The C compiler failed on the FMU's sources (message names the compiler and its first error)."""


def wrapper_dir() -> Path:
    """The folder of the FMI wrapper sources (see :func:`soccer_casadi.resources.resource_dir`)."""
    return resource_dir("fmu")


def compile_sources(source_dir: Path, output: Path, compiler: str | None = None,
                    extra_flags: tuple[str, ...] = ()) -> Path:
    """Compile every ``*.c`` in ``source_dir`` into the shared library ``output``.

    Parameters
    ----------
    source_dir : Path
        Folder with the FMU's C sources and headers.
    output : Path
        The ``.so`` to write.
    compiler : str, optional
        C compiler; default ``$CC`` or ``gcc``.
    extra_flags : tuple of str
        Further compiler flags (e.g. warnings as errors).
    """
    compiler = compiler or os.environ.get("CC", "gcc")
    if shutil.which(compiler) is None:
        raise FmuBuildError(f"C compiler {compiler!r} not found; install gcc or set CC")
    sources = sorted(str(p) for p in source_dir.glob("*.c"))
    command = [compiler, *CFLAGS, *extra_flags, "-I", str(source_dir), *sources, "-o", str(output), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        first = next((line for line in result.stderr.splitlines() if "error" in line), result.stderr.strip())
        raise FmuBuildError(f"{compiler} failed: {first}")
    return output


def scenario_json(scenario: Scenario) -> str:
    """The scenario as JSON, in the section layout of the ``models/`` TOML files.

    An air density that the standard atmosphere computed is left out (the file
    format takes either a density or an altitude/temperature/pressure); it is
    computed again, identically, when the scenario is read back.
    """
    sections = {("simulation" if k == "settings" else k): v for k, v in dataclasses.asdict(scenario).items()}
    if scenario.air.located:
        del sections["air"]["density"]
    return json.dumps(sections, indent=1)


def scenario_from_json(text: str, origin: str) -> Scenario:
    """The scenario written by :func:`scenario_json`; ``origin`` names the source in error messages."""
    return config.scenario_from_sections(json.loads(text), origin)


def _resource(path: str | Path, name: str) -> str:
    try:
        with zipfile.ZipFile(path) as archive:
            return archive.read(name).decode()
    except FileNotFoundError:
        raise InputFileError(f"no such file: {path}") from None
    except zipfile.BadZipFile:
        raise ParameterError(f"{path} is not an FMU (not a zip archive)") from None
    except KeyError:
        raise ParameterError(f"{path} has no {name}: it was not built by soccer fmu build") from None


def scenario_of_fmu(path: str | Path) -> Scenario:
    """The scenario an FMU built by :func:`build_fmu` was made from."""
    return scenario_from_json(_resource(path, SCENARIO_RESOURCE), f"{path}:{SCENARIO_RESOURCE}")


def build_info_of_fmu(path: str | Path) -> dict:
    """What built an FMU: ``generator`` (soccer-casadi version) and ``model_code_sha256``."""
    return json.loads(_resource(path, BUILD_RESOURCE))


def _guid(*parts: str) -> str:
    digest = hashlib.sha256("\0".join(parts).encode()).hexdigest()
    return "{" + str(uuid.UUID(digest[:32])) + "}"


def build_fmu(scenario: Scenario, fmi_version: int, output: str | Path, stop_time: float | None = None) -> Path:
    """Build the FMU of ``scenario`` for one FMI version.

    Parameters
    ----------
    scenario : Scenario
        The kick; its structure (drag law, ground, kick phase) is fixed in the
        FMU, its numbers become the FMU's parameters' start values.
    fmi_version : {2, 3}
    output : str or Path
        The ``.fmu`` file to write (overwritten).
    stop_time : float, optional
        DefaultExperiment stop time (s); defaults to the scenario's ``t_end``.

    Returns
    -------
    Path
        ``output``.
    """
    if fmi_version not in FMI_VERSIONS:
        raise ParameterError(f"FMI version must be 2 or 3, got {fmi_version!r}")
    output = Path(output)
    if output.suffix != ".fmu":
        raise ParameterError(f"the FMU file name must end in .fmu, got {str(output)!r}")
    wrapper = wrapper_dir()
    stop_time = scenario.settings.t_end if stop_time is None else float(stop_time)
    with tempfile.TemporaryDirectory(prefix="soccer_fmu_") as tmp:
        root = Path(tmp)
        sources = root / "sources"
        sources.mkdir()
        with BUILD_LOCK:  # the model's C; the compilation below runs unlocked
            model = HybridModel(scenario)
            interface = fmu_interface(model)
            functions = model_functions(model, interface)
            generated = generate_c(functions, sources)
            guid = _guid(str(fmi_version), *(p.read_text() for p in generated), repr(interface))
            (sources / "model_config.h").write_text(config_header(model, interface, functions, guid))
            (sources / HEADER_NAME).write_text(automaton_header(model.automaton))
        for name in COMMON_SOURCES + VERSION_SOURCES[fmi_version]:
            shutil.copy(wrapper / name, sources / Path(name).name)
        source_names = sorted(p.name for p in sources.iterdir())
        if fmi_version == 2:
            description = model_description_fmi2(interface, guid, MODEL_NAME, source_names, stop_time)
        else:
            description = model_description_fmi3(interface, guid, MODEL_NAME, stop_time)
            (sources / "buildDescription.xml").write_text(build_description_fmi3(MODEL_NAME, source_names))
        (root / "modelDescription.xml").write_text(description)
        (root / "resources").mkdir()
        (root / SCENARIO_RESOURCE).write_text(scenario_json(scenario))
        (root / BUILD_RESOURCE).write_text(json.dumps(
            {"generator": f"soccer-casadi {__version__}", "model_code_sha256": code_digest(generated)}, indent=1
        ))
        binaries = root / "binaries" / PLATFORM_FOLDER[fmi_version]
        binaries.mkdir(parents=True)
        compile_sources(sources, binaries / f"{MODEL_NAME}.so")
        output.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as archive:
            for path in sorted(root.rglob("*")):
                if path.is_file():
                    archive.write(path, path.relative_to(root).as_posix())
    return output
