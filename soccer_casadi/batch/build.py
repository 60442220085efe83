"""Compile the batch kernel's C once and keep it in a disk cache.

A kernel is its generated files (:func:`soccer_casadi.batch.codegen.generate_source`)
plus the hand-written C of the ``fmu/`` resource folder they use: the event
loop ``soccer_batch.c`` and the shared event engine ``soccer_events.c/.h``.
The shared library is stored as ``<cache>/batch-<key>.so`` where ``<key>`` is
a SHA-256 of all those files, the compiler command and the machine (the flags
include ``-march=native``, so a library built on one CPU is never loaded on
another). The cache folder is ``$SOCCER_CASADI_CACHE`` or
``~/.cache/soccer-casadi``. A build writes to a temporary file and renames it,
so concurrent builds (several processes, Dask workers) never see half a file.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path
from typing import Mapping

from soccer_casadi.batch.codegen import ENGINE_NAME, KERNEL_NAME, LOOP_NAME
from soccer_casadi.errors import BuildError
from soccer_casadi.resources import resource_dir

#: The compiler command; the source file and output are appended. gcc's znver1
#: tuning prefers 128-bit vectors; the lane steps of the kernel are ~14 % faster
#: with 256-bit ones on this machine.
COMPILE_FLAGS = ("-O3", "-march=native", "-mprefer-vector-width=256", "-fopenmp", "-fPIC", "-fvisibility=hidden", "-shared", "-fno-math-errno")


#: Libraries linked: libm, and on x86-64 Linux glibc's vector math library libmvec, whose
#: 4-lane exp, log and pow the lane steps call (:data:`soccer_casadi.batch.codegen._VECTOR_MATH`).
LINK_FLAGS = ("-lm", "-lmvec") if (platform.system(), platform.machine()) == ("Linux", "x86_64") else ("-lm",)


#: The hand-written C of every kernel, from the ``fmu/`` resource folder.
ENGINE_FILES = (ENGINE_NAME, LOOP_NAME, "soccer_events.h")


def cache_dir() -> Path:
    """The folder of compiled kernels: ``$SOCCER_CASADI_CACHE`` or ``~/.cache/soccer-casadi``."""
    env = os.environ.get("SOCCER_CASADI_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "soccer-casadi"


def _compiler() -> str:
    compiler = os.environ.get("CC", "gcc")
    if shutil.which(compiler) is None:
        raise BuildError(f"C compiler {compiler!r} not found; install gcc or set CC to a C compiler")
    return compiler


@lru_cache(maxsize=1)
def machine_signature() -> str:
    """What ``-march=native`` depends on: architecture, CPU model and flags."""
    parts = [platform.machine(), platform.system()]
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("model name", "flags")):
                parts.append(line)
            if line.startswith("flags"):
                break
    except OSError:
        parts.append(platform.processor())
    return "\n".join(parts)


def kernel_files(generated: Mapping[str, str]) -> dict[str, str]:
    """The generated files with the engine's files (:data:`ENGINE_FILES`) added, by name."""
    engine = resource_dir("fmu")
    return {**generated, **{name: (engine / name).read_text() for name in ENGINE_FILES}}


def cache_key(generated: Mapping[str, str]) -> str:
    """SHA-256 (first 24 hex digits) of the kernel's files, compiler command and machine."""
    digest = hashlib.sha256()
    files = kernel_files(generated)
    parts = [part for name in sorted(files) for part in (name, files[name])]
    for part in (*parts, _compiler(), " ".join(COMPILE_FLAGS + LINK_FLAGS), machine_signature()):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:24]


def compiled_library(generated: Mapping[str, str]) -> Path:
    """Path of the shared library of the generated files, compiling it if it is not cached."""
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    key = cache_key(generated)
    target = folder / f"batch-{key}.so"
    if target.is_file():
        return target
    with tempfile.TemporaryDirectory(dir=folder) as work:
        for name, text in kernel_files(generated).items():
            (Path(work) / name).write_text(text)
        built = Path(work) / "kernel.so"
        command = [_compiler(), *COMPILE_FLAGS, "-I", work, str(Path(work) / KERNEL_NAME), "-o", str(built), *LINK_FLAGS]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise BuildError(f"compiling the batch kernel failed: {result.stderr.strip()[:2000]}")
        os.replace(built, target)
    return target


@lru_cache(maxsize=16)
def load_library(path: str) -> ctypes.CDLL:
    """Load a compiled kernel once per process."""
    return ctypes.CDLL(path)
