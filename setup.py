"""Build of pinuam's compiled core, ``pinuam._fastloop`` (``csrc/*.cpp``).

Everything else about the package is in ``pyproject.toml``. The extension is compiled
against the headers of the pip Pinocchio (``libpinocchio``), Boost (``cmeel-boost``) and
Eigen (``cmeel-eigen``), which pip installs into the build environment (the
``[build-system]`` requirements); no Pinocchio library is linked.

It is required: where no C++17 compiler works, the install fails with one line that says
what failed and how to get the core (a compiler, or a prebuilt wheel: ``README.md``).
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import NoReturn

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

# the translation units (setuptools compiles them in sorted order, two at a time:
# RequiredBuildExt; the two binding units, the heaviest, come first):
# fastloop.cpp holds the loop and its bindings, bind_parts.cpp the other bindings, the
# other two the Pinocchio algorithms the parts call (csrc/pin_instances.hpp)
SOURCES = [
    "csrc/fastloop.cpp",
    "csrc/bind_parts.cpp",
    "csrc/pin_dynamics.cpp",
    "csrc/pin_kinematics.cpp",
]
# compiler processes at once unless --parallel/-j N or PINUAM_BUILD_JOBS says otherwise
# (docs/speed.md): `PINUAM_BUILD_JOBS=1 pip install .` on a machine with 3 GB to spare
DEFAULT_JOBS = 2


def _cmeel_includes() -> list[str]:
    """Include folders of the cmeel prefix that holds Pinocchio's headers, with Eigen's."""
    for base in sys.path:
        inc = Path(base) / "cmeel.prefix" / "include"
        if (inc / "pinocchio" / "multibody.hpp").is_file():
            dirs = [str(inc)]
            if (inc / "eigen3" / "Eigen").is_dir():
                dirs.append(str(inc / "eigen3"))
            return dirs
    return []


def _pybind11_include() -> list[str]:
    try:
        import pybind11
    except ImportError:
        return []
    return [pybind11.get_include()]


class RequiredBuildExt(build_ext):
    """``build_ext`` whose failure stops the install with one line: what failed, what to do."""

    def run(self) -> None:
        """Build the extensions; a failure is fatal (:func:`_fail`)."""
        if not _cmeel_includes() or not _pybind11_include():
            _fail("Pinocchio's or pybind11's headers are not in the build environment")
        try:
            super().run()
        except Exception as exc:  # noqa: BLE001 - every build failure gets the one line
            _fail(_one_line(exc))

    def build_extension(self, ext: Extension) -> None:
        """Build one extension (a failure is fatal: :meth:`run`).

        An editable install (``pip install -e .[extra]``) builds in a fresh temporary
        folder every time: the extension already in the source tree is reused when its
        stamp (a hash of the sources, the flags and the headers' versions) is current, so
        adding an extra does not recompile the loop, nor does ``pip wheel .`` after an
        editable install (CI packs the binary its tests ran into the wheel: ``.ci/run``).
        """
        here = Path(__file__).resolve().parent
        cached = here / self.get_ext_filename(ext.name)
        stamp_file = cached.with_name(cached.name + ".stamp")
        stamp = _stamp(ext)
        out = Path(self.get_ext_fullpath(ext.name)).resolve()
        if (cached.is_file() and stamp_file.is_file() and stamp_file.read_text() == stamp
                and cached.resolve() != out):  # fmt: skip
            out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(cached, out)
            print(f"pinuam: the compiled loop is current ({cached.name}), not rebuilt")
            return
        self._compile_in_parallel()
        super().build_extension(ext)
        # an editable or in-place build puts the binary in the source tree: stamp it there
        if out.is_file() and (self.inplace or getattr(self, "editable_mode", False)):
            stamp_file.write_text(stamp)

    def _compile_in_parallel(self) -> None:
        """Let the compiler's ``compile`` run one process per source, ``jobs`` at once.

        setuptools' ``--parallel`` builds extensions in parallel, not one extension's
        sources: this spreads the sources over ``--parallel N`` threads (default
        :data:`DEFAULT_JOBS`; ``-j 1`` compiles one at a time, for a machine short of
        memory), each running its own compiler process.
        """
        jobs = self.parallel if isinstance(self.parallel, int) and self.parallel > 0 else 0
        jobs = jobs or _env_jobs() or DEFAULT_JOBS
        compile_one = self.compiler.compile
        if jobs < 2 or getattr(compile_one, "pinuam_parallel", False):
            return

        def compile_all(sources: list[str], *args: object, **kwargs: object) -> list[str]:
            with ThreadPoolExecutor(max_workers=jobs) as pool:
                parts = list(pool.map(lambda src: compile_one([src], *args, **kwargs), sources))
            return [obj for objs in parts for obj in objs]

        compile_all.pinuam_parallel = True  # type: ignore[attr-defined]
        self.compiler.compile = compile_all


def _stamp(ext: Extension) -> str:
    """A hash of what the extension's binary depends on: sources, flags, headers' versions."""
    h = hashlib.sha256()
    for name in (*ext.sources, *ext.depends):
        h.update(Path(name).read_bytes())
    # the flags without the include folders (each build environment has its own path)
    flags = [f for f in ext.extra_compile_args if f != "-isystem" and not os.path.isabs(f)]
    h.update(repr((flags, ext.define_macros, sys.version)).encode())
    for inc in _cmeel_includes():
        for header in ("pinocchio/config.hpp", "Eigen/src/Core/util/Macros.h"):
            f = Path(inc) / header
            if f.is_file():
                h.update(f.read_bytes())
    return h.hexdigest()


def _one_line(exc: BaseException) -> str:
    """``exc`` as its type and the start of its message, on one line.

    A compiler that ran and failed is named with its exit status, not its whole command
    line (the compiler's own errors are printed above).
    """
    text = " ".join(str(exc).split())
    ran = re.search(r"Command '\[?'?([^',\]]+).*returned non-zero exit status (\d+)", text)
    if ran:
        return f"{ran[1]} exited with status {ran[2]}; its errors are above"
    return f"{type(exc).__name__}: {text[:200]}"


def _env_jobs() -> int:
    """``PINUAM_BUILD_JOBS`` (pip passes no ``-j`` to ``build_ext``): 0 when unset."""
    raw = os.environ.get("PINUAM_BUILD_JOBS", "").strip()
    if not raw:
        return 0
    if not raw.isdigit() or int(raw) < 1:
        raise SystemExit(f"pinuam: PINUAM_BUILD_JOBS must be a whole number >= 1, got {raw!r}")
    return int(raw)


def _fail(why: str) -> NoReturn:
    """Stop the build: the compiled core is required (there is no fallback without it)."""
    raise SystemExit(
        f"pinuam: the compiled core pinuam._fastloop did not build ({why}); building it "
        "needs a C++17 compiler (g++ or clang++: e.g. apt-get install g++, or xcode-select "
        "--install) and about 5 GB of memory (3 GB with PINUAM_BUILD_JOBS=1); or install a "
        "prebuilt pinuam wheel, which needs no compiler (README.md, Install)"
    )


def _extensions() -> list[Extension]:
    # no headers here (an sdist or egg_info outside pip's build environment): the build
    # itself fails with the one line (RequiredBuildExt.run)
    includes = _cmeel_includes()
    pybind = _pybind11_include()
    return [
        Extension(
            "pinuam._fastloop",
            sources=SOURCES,
            # every other file of csrc/ (the parts' headers): an edited one is a new stamp
            depends=sorted(
                str(p) for p in Path("csrc").iterdir() if p.is_file() and str(p) not in SOURCES
            ),
            # third-party headers as system headers: -Wall -Wextra judge pinuam's code only
            include_dirs=[],
            language="c++",
            define_macros=[
                ("NDEBUG", None),
                # Pinocchio's own interface definitions (its CMake pinocchio_headers target)
                ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
                ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
                ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
            ],
            # -O3 (after Python's own flags, so it wins), no -march=native or -ffast-math:
            # the wheel runs on any CPU of its architecture; no debug information (-g0:
            # Python's own CFLAGS carry -g, which doubles the memory the compile needs)
            extra_compile_args=[
                *(f for d in (*pybind, *includes) for f in ("-isystem", d)),
                "-std=c++17",
                "-O3",
                "-g0",
                "-fvisibility=hidden",
                "-Wall",
                "-Wextra",
            ],
        )
    ]


setup(ext_modules=_extensions(), cmdclass={"build_ext": RequiredBuildExt})
