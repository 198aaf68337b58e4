"""Write the images of docs/gallery.md into docs/gallery/ (run from the repository root).

Figures 4-18 come from :func:`pinuam.viz.plots.write_paper_figures` (the 12 paper cases are
simulated first, about 15 s), Figure 19 from a coarse workspace scan of each arm
(``--rays``, default 48; the paper uses 720), and two 3D stroboscopic views from
``pinuam.viz.meshcat.write_png`` (needs headless ``chromium`` on PATH; skipped without).
Every PNG is reduced to a 256-colour palette so that each stays near 100 kB.

Usage::

    python docs/make_gallery.py [--rays N] [--out docs/gallery]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from PIL import Image

import pinuam
from pinuam import workspace
from pinuam.viz import meshcat as mv
from pinuam.viz import plots
from pinuam.viz.workspace_plot import plot_workspaces

#: Resolution of the 2D figures [dpi].
DPI = 100


def small_png(src: Path, dst: Path, max_width: int = 1000) -> Path:
    """Copy ``src`` to ``dst`` as a palette PNG at most ``max_width`` px wide."""
    img = Image.open(src).convert("RGB")
    if img.width > max_width:
        img = img.resize((max_width, round(img.height * max_width / img.width)), Image.LANCZOS)
    img.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(dst, optimize=True)
    return dst


def paper_figures(out: Path) -> list[Path]:
    """Figures 4-18 of the paper, reproduced."""
    with tempfile.TemporaryDirectory() as tmp:
        return [small_png(p, out / p.name) for p in plots.write_paper_figures(tmp, dpi=DPI)]


def workspace_figure(out: Path, rays: int) -> Path:
    """Figure 19 (coarse: ``rays`` rays per arm)."""
    scans = [workspace.scan(pinuam.UAM.planar(n), rays=rays) for n in (3, 4)]
    with tempfile.TemporaryDirectory() as tmp:
        png = Path(tmp) / "fig19.png"
        plot_workspaces(scans, png, dpi=DPI)
        return small_png(png, out / "fig19_workspace.png")


def strobe_3d(out: Path) -> list[Path]:
    """3D stroboscopic views: the 4 DOF planar UAM (side) and the hextilt (oblique)."""
    if mv.find_chromium() is None:
        print("no chromium on PATH: 3D views skipped", file=sys.stderr)
        return []
    planar = pinuam.UAM.planar(4)
    hextilt = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    cases = {
        "strobe3d_circle_4dof.png": (
            planar,
            {c: pinuam.simulate(planar, "circle", c) for c in ("pseudoinverse", "nullspace")},
        ),
        "strobe3d_circle_hextilt.png": (
            hextilt,
            {
                c: pinuam.simulate(hextilt, "circle", c, t_max=6.0)
                for c in ("pseudoinverse", "nullspace")
            },  # fmt: skip
        ),
    }
    written = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, (uam, runs) in cases.items():
            vis = mv.offline_visualizer()
            layout = mv.draw_strobe(vis, runs, uam, layout=mv.Layout(aspect=None))
            png = mv.write_png(vis, layout, Path(tmp) / name, height=560)
            written.append(small_png(png, out / name))
    return written


def main(argv: list[str] | None = None) -> int:
    """Write the gallery's images; print each with its size."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rays", type=int, default=48, help="rays per workspace scan (default 48)")
    p.add_argument("--out", default=str(Path(__file__).parent / "gallery"))
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = [*paper_figures(out), workspace_figure(out, args.rays), *strobe_3d(out)]
    for path in written:
        print(f"{path}  {path.stat().st_size / 1e3:.0f} kB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
