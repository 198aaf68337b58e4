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

import os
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
        """Build one extension; a failure prints one line and leaves it out."""
        try:
            super().build_extension(ext)
        except Exception as exc:  # noqa: BLE001
            _skip(f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}")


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
            depends=sorted(str(p) for p in Path("csrc").glob("*.hpp")),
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
            # the wheel runs on any CPU of its architecture; no fused multiply-adds, so an
            # aarch64 build rounds as an x86-64 one does; no debug information (-g0:
            # Python's own CFLAGS carry -g, which doubles the memory the compile needs)
            extra_compile_args=[
                *(f for d in (*pybind, *includes) for f in ("-isystem", d)),
                "-std=c++17",
                "-O3",
                "-g0",
                "-ffp-contract=off",
                "-fvisibility=hidden",
                "-Wall",
                "-Wextra",
            ],
            optional=True,
        )
    ]


setup(ext_modules=_extensions(), cmdclass={"build_ext": OptionalBuildExt})
