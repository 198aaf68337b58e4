"""Build of pinuam's optional compiled loop, ``pinuam._fastloop`` (``csrc/fastloop.cpp``).

Everything else about the package is in ``pyproject.toml``. The extension is compiled
against the headers of the pip Pinocchio (``libpinocchio``), Boost (``cmeel-boost``) and
Eigen (``cmeel-eigen``), which pip installs into the build environment (the
``[build-system]`` requirements); no Pinocchio library is linked.

It is optional: where no C++ compiler works, or with ``PINUAM_NO_COMPILE=1``, the build
prints one line and installs the package without it, and pinuam runs its Python loop
(same results, slower; ``pinuam info`` and :func:`pinuam.sim.fast.build_info` tell).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

SOURCE = "csrc/fastloop.cpp"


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


class OptionalBuildExt(build_ext):
    """``build_ext`` that says in one line why the compiled loop was not built, and goes on."""

    def run(self) -> None:
        """Build the extensions; a failure prints one line and leaves them out."""
        try:
            super().run()
        except Exception as exc:  # noqa: BLE001 - any build failure falls back
            _skip(f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}")

    def build_extension(self, ext: Extension) -> None:
        """Build one extension; a failure prints one line and leaves it out.

        An editable install (``pip install -e .[extra]``) builds in a fresh temporary
        folder every time: the extension already in the source tree is reused when its
        stamp (a hash of the sources, the flags and the headers' versions) is current, so
        adding an extra does not recompile the loop.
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
        try:
            super().build_extension(ext)
        except Exception as exc:  # noqa: BLE001
            _skip(f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}")
            return
        # an editable or in-place build puts the binary in the source tree: stamp it there
        if out.is_file() and (self.inplace or getattr(self, "editable_mode", False)):
            stamp_file.write_text(stamp)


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


def _skip(why: str) -> None:
    if os.environ.get("PINUAM_REQUIRE_COMPILED", "") not in ("", "0"):
        # CI and packagers: a compiled loop that fails to build is an error, never a
        # silent fallback to the Python loop
        raise SystemExit(f"pinuam: the compiled loop did not build ({why})")
    print(
        f"pinuam: the compiled loop is not built ({why}); pinuam will use its Python loop",
        file=sys.stderr,
    )


def _extensions() -> list[Extension]:
    if os.environ.get("PINUAM_NO_COMPILE", "") not in ("", "0"):
        _skip("PINUAM_NO_COMPILE is set")
        return []
    includes = _cmeel_includes()
    pybind = _pybind11_include()
    if not includes or not pybind:
        _skip("Pinocchio's or pybind11's headers are not in the build environment")
        return []
    return [
        Extension(
            "pinuam._fastloop",
            sources=[SOURCE],
            # every other file of csrc/ (the parts' headers): an edited one is a new stamp
            depends=sorted(
                str(p) for p in Path("csrc").iterdir() if p.is_file() and str(p) != SOURCE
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
            optional=True,
        )
    ]


setup(ext_modules=_extensions(), cmdclass={"build_ext": OptionalBuildExt})
