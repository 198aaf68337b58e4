"""``examples/paper_case.toml`` through the library (what ``pinuam run`` does).

Run: ``python examples/experiment_file.py [OUT_DIR]`` (``PINUAM_EXAMPLE_T_MAX=1`` for a
quick run; the outputs go to OUT_DIR, default the file's ``output.dir``).
"""

from __future__ import annotations

import sys
from pathlib import Path

from _cap import t_max

from pinuam.experiment import load_experiment, run_experiment, write_outputs


def main(out_dir: str | None = None) -> None:
    """Load, validate, run and write the experiment; print its metrics table."""
    exp = load_experiment(Path(__file__).with_name("paper_case.toml"))
    cap = t_max()
    if cap is not None:
        exp = exp.with_options(t_max=cap)
    if out_dir is not None:
        exp = exp.with_output(dir=out_dir)
    done = run_experiment(exp)  # everything is validated before the first run
    print(done.table())
    for path in write_outputs(done):
        print(f"wrote {path}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
