"""The reference study's two problems with fully parameterized beams: what method T does to the joint
strains when each node carries its whole gradient matrix.

The stepped beam and the folded beam of the study (ancf.studies.benchmarks) in the x-y plane, their
members of kind "frame" (position and three gradients per node) or, for comparison, the study's
own cables, joined by method T (the joint's gradient matrix shared through constant rotations) or
method C (three rotation rows). For each, the kinematic joint strain (the end element's own axial
strain) and the force-balance one (the end force along the tangent over EA) of both members at the
study's instants, solved at h = 0.01 s with generalized-alpha (rho_inf = 0.8).

    python benchmarks/study_frames.py              # 8 and 32 elements per member
    python benchmarks/study_frames.py --elements 8
"""

import argparse
import time
import warnings
from dataclasses import replace

import ancf
from ancf.studies.benchmarks import FOLDED, STEPPED, folded_beam, stepped_beam

NEWTON = ancf.Newton(rtol=1e-10, xtol=1e-12)
PROBLEMS = {
    "stepped beam (H2 = 4 mm)": (lambda method, n: stepped_beam(method, 0.004, n), (STEPPED["t_report"], 2.5)),
    "folded beam (90 degrees)": (lambda method, n: folded_beam(method, n), (FOLDED["t_report"], FOLDED["t_end"])),
}


def as_frames(planar: ancf.Structure) -> ancf.Structure:
    """The planar structure in space, its members fully parameterized beams."""
    s = planar.in_space()
    s.members = [replace(m, kind="frame") for m in s.members]
    return s


def joint_strains(structure: ancf.Structure, times) -> list[list]:
    """(kinematic, force-balance) strain of each joint side at each instant."""
    system = ancf.System(structure)
    trajectory = ancf.solve_dynamic(system, max(times), 0.01, newton=NEWTON, output_times=list(times))
    return [
        [(d.strain, d.force_strain) for d in ancf.joint_sides(system, trajectory.q[i], trajectory.a[i], t)]
        for i, t in enumerate(trajectory.t)
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, nargs="+", default=[8, 32])
    args = parser.parse_args()
    warnings.simplefilter("ignore", ancf.ObjectivityWarning)  # in the plane, method T is objective
    print("| problem | elements | element | method | t [s] | first member: kinematic / force balance | "
          "second member: kinematic / force balance |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for problem, (build, times) in PROBLEMS.items():
        for n in args.elements:
            for kind in ("cable", "frame"):
                for method in ("transformation", "constraint"):
                    planar = build(method, n)
                    start = time.perf_counter()
                    rows = joint_strains(planar if kind == "cable" else as_frames(planar), times)
                    for t, sides in zip(times, rows):
                        cells = " | ".join(f"{k:.4e} / {f:.4e}" for k, f in sides)
                        print(f"| {problem} | {n} | {kind} | {method[0].upper()} | {t:g} | {cells} |")
                    print(f"<!-- {problem}, {n}, {kind}, {method}: {time.perf_counter() - start:.1f} s -->")


if __name__ == "__main__":
    main()
