"""The tip deflection of examples/spin_up.toml in the frame turning with the hub, against the
floating-frame modal reference of the tests (tests/rotating_beam.py, with and without the
centrifugal stiffening): docs/img/spin_up_tip.png.

    python examples/spin_up_figure.py --out docs/img/spin_up_tip.png
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from ancf.io import read_model

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))  # the reference is the tests' own, independent of ancf
from rotating_beam import floating_frame_tip_deflection  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/spin_up_tip.png"))
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = read_model(HERE / "spin_up.toml")
    results = model.solve()
    drive = model.structure.drives[0]
    theta = drive.angle(results.t)[0]
    tip = results.node_coordinates("beam")[:, -1, :2]
    w = -np.sin(theta) * tip[:, 0] + np.cos(theta) * tip[:, 1]  # across the beam, in the turning frame
    beam = model.structure.members[0]
    omega, duration = drive.angle.parameters
    reference = floating_frame_tip_deflection(results.t, beam.length, beam.rho_A, beam.EI, duration, omega)
    early = results.t <= 8.0
    unstiffened = floating_frame_tip_deflection(
        results.t[early], beam.length, beam.rho_A, beam.EI, duration, omega, stiffening=False
    )
    print(f"largest |w|: ancf {np.abs(w).max():.4f} m, reference {np.abs(reference).max():.4f} m; largest "
          f"difference {np.abs(w - reference).max():.2e} m")  # fmt: skip

    fig, ax = plt.subplots(figsize=(6.5, 4), layout="constrained")
    ax.plot(results.t, w, "-", lw=2, label=f"ancf, {beam.elements} elements, drive on the hub")
    ax.plot(results.t, reference, "k--", label="floating frame, 4 modes, with stiffening")
    ax.plot(results.t[early], unstiffened, ":", color="C3", label="floating frame without stiffening")
    ax.set_ylim(1.3 * reference.min(), -0.6 * reference.min())
    ax.axvline(duration, color="0.7", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tip deflection in the hub frame [m]")
    ax.set_title(f"spin-up to {omega:g} rad/s in {duration:g} s")
    ax.legend(fontsize="small", loc="lower right")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
