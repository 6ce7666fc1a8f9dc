"""``make demo``: the main job on its built-in default.

Until a pretrained agent ships, the demo is the paper's Fig. 6 simulation
(U0 = 1.6 m/s, g = 0.2 mm, f1/f2 = 100/105 Hz): it prints the measured
numbers beside the paper's and writes the Fig. 6 panels.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .analysis import summarize
from .params import FoldParams
from .simulate import simulate
from .stability import critical_velocity


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out", help="output folder (default out/)")
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    fold = FoldParams(g=0.2e-3)
    tr = simulate(fold, u0=1.6, duration=1.0)
    s = summarize(tr)
    c = critical_velocity(fold)
    rows = [
        ("Q (l/s)", "0.18", f"{tr.q * 1e3:.4f}"),
        ("P_lungs (Pa)", "380", f"{tr.p_lungs:.1f}"),
        ("regime", "regular, impacts", f"{s.regime}, F_H max {s.fh_max * 1e3:.2f} mN"),
        ("F0 (Hz)", "≈ 100", f"{s.f0:.3f}"),
        ("OQ", "0 < OQ < 1", f"{s.oq:.3f}"),
        ("σ_max (Pa)", "0–3000 (Fig. 11)", f"{s.sigma_max:.0f}"),
        ("P_sub,crit (Pa), Table 1", "152", f"{c.p_sub:.1f} ({c.kind})"),
    ]
    w = max(len(r[0]) for r in rows)
    print("Fig. 6 case: U0 = 1.6 m/s, g = 0.2 mm, f1 = 100 Hz, f2 = 105 Hz (second half of 1 s)")
    print(f"{'quantity':<{w}}  {'paper':<18} vf-gym")
    for q, pv, v in rows:
        print(f"{q:<{w}}  {pv:<18} {v}")
    from dataclasses import replace

    from .plots import fig6

    path = out / "fig6.png"
    fig6(replace(tr, data=tr.data[tr.t <= 0.12]), path)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
