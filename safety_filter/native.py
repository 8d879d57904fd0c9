"""Native code for the per-tick casadi functions: generated C, compiled once, cached on disk.

casadi's virtual machine runs the filter's per-tick function (about 40 000 instructions for
K = 20 people) in roughly 150-250 us on a 2-core machine; the same function as C compiled with
``cc -O2`` runs about 4 times faster. :func:`native` returns the compiled function when a C
compiler is available, else the function itself (the results are the same to rounding).

- The shared library is cached under :func:`cache_dir`, named by a hash of the generated source,
  the compiler and its flags: a configuration is compiled once per machine (3-6 s for the
  default K = 20 on a 2-core machine, 15-40 s for K = 100; later constructions load it in
  milliseconds).
- Every loaded library is checked against the virtual machine on a seeded input before use.
- Modes (``FilterConfig.native``): "auto" (compile when a compiler exists, else the virtual
  machine, logged), "off", "require" (raise :class:`~.exceptions.NativeCodeError` when not
  possible). The environment variable ``SAFETY_FILTER_NATIVE=off`` (or ``0``) turns "auto" into
  "off" (the test suite uses it; one test compiles a small function); other values than off, 0
  and auto are refused (:class:`~.exceptions.ConfigError`).
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from .exceptions import ConfigError, NativeCodeError

logger = logging.getLogger(__name__)

MODES = ("auto", "off", "require")
#: Optimisation flags: -O2 runs the per-tick function 14-17 % faster than -O1 and compiles in
#: about the same time (about 3 s for the Scout Mini's K = 20 on a 2-core machine).
FLAGS = ("-O2", "-fPIC", "-shared")
#: Longest compilation accepted [s].
COMPILE_TIMEOUT = 600.0
#: Largest difference [relative] accepted between the library and the virtual machine.
CHECK_TOLERANCE = 1e-9

_loaded: dict[tuple[int, str], tuple[ca.Function, ca.Function]] = {}


def cache_dir() -> Path:
    """Where compiled libraries are kept: ``$SAFETY_FILTER_CACHE``, else
    ``$XDG_CACHE_HOME/safety-filter``, else ``~/.cache/safety-filter``."""
    explicit = os.environ.get("SAFETY_FILTER_CACHE")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "safety-filter"


def compiler() -> str | None:
    """The C compiler: ``$CC``, else the first of cc, gcc, clang on the PATH (None: none)."""
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


#: Values of ``SAFETY_FILTER_NATIVE`` (case-insensitive): "off"/"0" turn "auto" off; "on", "1",
#: "auto" or unset leave the mode as configured. Anything else is a ConfigError naming it.
ENVIRONMENT_VALUES = ("", "auto", "on", "1", "off", "0")


def effective_mode(mode: str) -> str:
    """``mode`` after the ``SAFETY_FILTER_NATIVE`` override ("off" turns "auto" off)."""
    if mode not in MODES:
        raise ValueError(f"native mode must be one of {MODES}, got {mode!r}")
    given = os.environ.get("SAFETY_FILTER_NATIVE", "")
    if given.strip().lower() not in ENVIRONMENT_VALUES:
        raise ConfigError(
            f"environment variable SAFETY_FILTER_NATIVE={given!r}: expected off, 0, on, 1 or auto"
        )
    if mode == "auto" and given.strip().lower() in ("0", "off"):
        return "off"
    return mode


def native(function: ca.Function, mode: str = "auto") -> ca.Function:
    """``function`` compiled to native code (same inputs and outputs), or ``function`` itself
    when ``mode`` is "off" or, in "auto", when that is not possible (logged once)."""
    mode = effective_mode(mode)
    if mode == "off":
        return function
    key = (id(function), mode)
    if key in _loaded and _loaded[key][0] is function:
        return _loaded[key][1]
    try:
        compiled = _compiled(function)
    except NativeCodeError as err:
        if mode == "require":
            raise
        logger.warning("%s: using casadi's virtual machine (%s)", function.name(), err)
        compiled = function
    _loaded[key] = (function, compiled)  # keeps ``function`` alive: its id stays unique
    return compiled


def _compiled(function: ca.Function) -> ca.Function:
    cc = compiler()
    if cc is None:
        raise NativeCodeError("no C compiler found (set CC, or install cc/gcc/clang)")
    directory = cache_dir()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        library = _library(function, cc, directory)
        loaded = ca.external(function.name(), str(library))
    except (OSError, RuntimeError) as err:  # unwritable cache, failed code generation or load
        raise NativeCodeError(f"{function.name()}: {err}") from err
    _check(function, loaded)
    return loaded


def _library(function: ca.Function, cc: str, directory: Path) -> Path:
    """The cached shared library of ``function`` in ``directory``, compiled when missing."""
    name = function.name()
    with tempfile.TemporaryDirectory(dir=directory) as work:
        source = Path(work) / f"{name}.c"
        generator = ca.CodeGenerator(source.name, {"with_header": False})
        generator.add(function)
        generator.generate(f"{work}/")
        text = source.read_bytes()
        digest = hashlib.sha256(text + f"{cc} {' '.join(FLAGS)} {ca.__version__}".encode())  # type: ignore[attr-defined]
        library = directory / f"{name}-{digest.hexdigest()[:20]}.so"
        if library.exists():
            return library
        logger.info(
            "compiling %s to native code once (%d kB of C; cached in %s)",
            name,
            len(text) // 1024,
            directory,
        )
        partial = Path(work) / "out.so"
        try:
            subprocess.run(
                [cc, *FLAGS, str(source), "-o", str(partial)],
                check=True,
                capture_output=True,
                timeout=COMPILE_TIMEOUT,
            )
        except subprocess.SubprocessError as err:
            detail = (getattr(err, "stderr", b"") or b"")[-500:].decode(errors="replace")
            raise NativeCodeError(f"{cc} failed on {name}: {err} {detail}") from err
        os.replace(partial, library)  # atomic: concurrent processes never see half a file
    return library


def _check(reference: ca.Function, loaded: ca.Function) -> None:
    """The library gives the virtual machine's outputs on a seeded input (else it is refused)."""
    rng = np.random.default_rng(0)
    inputs = [rng.uniform(-1.0, 1.0, reference.size_in(i)) for i in range(reference.n_in())]
    expected = reference.call(inputs)
    actual = loaded.call(inputs)
    want: object  # a DM, then as an array
    got: object
    for index, (want, got) in enumerate(zip(expected, actual, strict=True)):
        want, got = np.asarray(want), np.asarray(got)
        same = np.allclose(got, want, rtol=CHECK_TOLERANCE, atol=CHECK_TOLERANCE, equal_nan=True)
        if not same:
            raise NativeCodeError(
                f"{loaded.name()}: output {reference.name_out(index)} differs from casadi's"
            )


__all__ = ["MODES", "cache_dir", "compiler", "effective_mode", "native"]
