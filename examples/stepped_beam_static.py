"""The stepped straight beam of the reference study as a static cantilever under an axial tip load.

Clamped at A, pulled along its axis at C: the axial force is the same in both members, so the
strain at the joint B must jump by H1/H2. Method C gets that from the kinematics; method T forces
equal strains on both sides; the force-balance recovery gets the jump with either.
Writes joint_strains.csv (and strain_along_beam.png if matplotlib is installed) to --out.
"""

import argparse
import csv
from pathlib import Path

import ancf

H1, WIDTH, E, RHO = 0.008, 0.0325, 6.895e9, 2766.0


def stepped_beam(method: str, H2: float, elements: int, tension: float) -> ancf.Structure:
    s = ancf.Structure(joint_method=method)
    s.add_member("AB", (0, 0), (0.9, 0), elements=elements, width=WIDTH, height=H1, E=E, density=RHO)
    s.add_member("BC", (0.9, 0), (1.8, 0), elements=elements, width=WIDTH, height=H2, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    s.add_point_load((1.8, 0), (tension, 0.0))
    return s


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/example"))
    args = parser.parse_args()
    rows = []
    solutions = {}
    for method in ("transformation", "constraint"):
        for H2 in (0.004, 0.002, 0.001):
            system = ancf.System(stepped_beam(method, H2, elements=8, tension=100.0))
            sol = ancf.solve_static(system, load_steps=1)
            left, right = ancf.joint_sides(system, sol.q)
            solutions[method, H2] = sol
            for recovery, a, b in (
                ("kinematic", left.strain, right.strain),
                ("force", left.force_strain, right.force_strain),
            ):
                rows.append(dict(method=method, recovery=recovery, H2=H2, strain_left=a, strain_right=b, ratio=b / a))
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "joint_strains.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"{'method':15s} {'recovery':10s} {'H2':>6s} {'strain_left':>12s} {'strain_right':>12s} {'ratio':>7s}")
    for r in rows:
        print(
            f"{r['method']:15s} {r['recovery']:10s} {r['H2']:6.3f} {r['strain_left']:12.4e} "
            f"{r['strain_right']:12.4e} {r['ratio']:7.3f}  (H1/H2 = {H1 / r['H2']:.0f})"
        )
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(7, 4))
    for (method, H2), sol in solutions.items():
        if H2 != 0.004:
            continue
        for name, offset in (("AB", 0.0), ("BC", 0.9)):
            v = ancf.along_member(sol.system, sol.q, name)
            ax.plot(v.s + offset, v.strain, label=f"{method} {name}")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("axial strain")
    ax.set_title("Stepped beam under axial tension, H2 = 0.004 m, 8 elements per member")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "strain_along_beam.png", dpi=120)
    print(f"wrote {args.out / 'joint_strains.csv'} and {args.out / 'strain_along_beam.png'}")


if __name__ == "__main__":
    main()
