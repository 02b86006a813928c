"""Is each joint method objective in space? The spurious strain of rigid rotations, measured.

A rigid rotation of a whole free structure must leave zero strain energy, zero elastic force and
zero joint strains. For three structures of 3D cables in the x-y plane (an L of two members at a
right angle, a T of three members at one joint, the reference study's folded beam without its
support), each joint method and rotations by 0 to 180 degrees about x, y, z and an oblique axis,
this prints the strain energy U [J], the largest elastic force |F_int| [N] and the largest
force-balance joint strain after the rotation (ancf.rigid_rotation: every reduced coordinate turns
with the block that holds it; method T's joint slope g turns to R g, so a member's slope becomes
A^i R g). Then the same for a rigid spin in dynamics: the structure set spinning at `rate` about
each axis for a quarter turn (method C from ancf.rigid_velocity; method T, which cannot represent
a spin out of its joints' plane, from the rate of rigid_rotation), its largest strain energy over
the quarter turn beside method C's, which is the physical (centrifugal) one.

    python benchmarks/objectivity.py            # the table of rotations and the spins
    python benchmarks/objectivity.py --quick    # fewer angles, no spins
"""

import argparse
import math
import sys
import warnings

import numpy as np

import ancf
from ancf.geometry import rotation_about
from ancf.studies.benchmarks import folded_beam
from ancf.system import evaluate

STEEL = dict(width=0.01, height=0.01, E=2e11, density=7800.0)
AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0), "oblique": (1.0, -2.0, 0.5)}
METHODS = ("transformation", "constraint")


def l_frame(method: str) -> ancf.Structure:
    s = ancf.Structure(dimension=3, joint_method=method)
    s.add_member("a", (0, 0, 0), (1, 0, 0), elements=4, **STEEL)
    s.add_member("b", (1, 0, 0), (1, 1, 0), elements=4, **STEEL)
    return s


def t_frame(method: str) -> ancf.Structure:
    s = ancf.Structure(dimension=3, joint_method=method)
    s.add_member("a", (0, 0, 0), (1, 0, 0), elements=4, **STEEL)
    s.add_member("b", (1, 0, 0), (2, 0, 0), elements=4, **STEEL)
    s.add_member("c", (1, 0, 0), (1, 1, 0), elements=4, **STEEL)
    return s


def folded(method: str) -> ancf.Structure:
    s = folded_beam(method, 4).in_space()
    s.supports.clear()
    s.gravity = (0.0, 0.0, 0.0)
    return s


STRUCTURES = {"L (2 members, 90 deg)": l_frame, "T (3 members)": t_frame, "folded beam (study)": folded}


def system_of(structure: ancf.Structure) -> ancf.System:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ancf.ObjectivityWarning)  # measured here
        return ancf.System(structure)


def spurious(system: ancf.System, q: np.ndarray) -> tuple[float, float, float]:
    """Strain energy, largest elastic force, largest force-balance joint strain at q (no loads)."""
    U = system.energies(q, np.zeros(system.n))[1]
    R = np.zeros(system.N)
    evaluate(system.equations(), q, q, np.zeros(system.m), 1.0, 0.0, 0.0, 0.0, R, R[:0], False, False)
    strain = max(abs(side.force_strain) for side in ancf.joint_sides(system, q))
    return U, float(np.abs(R[: system.n]).max()), strain


def spin_velocity(system: ancf.System, axis: np.ndarray, rate: float) -> np.ndarray:
    """Reduced velocities of a spin about axis: rigid_velocity where the map can represent it,
    else the rate of rigid_rotation (central difference)."""
    try:
        return ancf.rigid_velocity(system, angular_velocity=rate * axis)
    except ValueError:
        eps = 1e-6
        ahead = ancf.rigid_rotation(system, rotation_about(axis, eps))
        behind = ancf.rigid_rotation(system, rotation_about(axis, -eps))
        return rate * (ahead - behind) / (2 * eps)


def rotations(angles) -> None:
    print("rigid rotations (zero is right): strain energy U [J], max |F_int| [N], max force-balance joint strain")
    print(f"{'structure':<22} {'method':<15} {'axis':<8} " + " ".join(f"{a:>9g} deg" for a in angles))
    for name, build in STRUCTURES.items():
        for method in METHODS:
            system = system_of(build(method))
            for axis, direction in AXES.items():
                cells = [
                    spurious(system, ancf.rigid_rotation(system, rotation_about(direction, math.radians(a))))
                    for a in angles
                ]
                for k, what in enumerate(("U", "|F|", "eps_j")):
                    label = f"{name:<22} {method:<15} {axis:<8}" if k == 0 else " " * 47
                    print(f"{label} {what:<5}" + " ".join(f"{c[k]:13.2e}" for c in cells))


def spins(rate: float, h: float) -> None:
    t_end = 0.25 * 2 * math.pi / rate
    print(f"\nrigid spin at {rate} rad/s for a quarter turn (h = {h} s): largest strain energy [J] and joint strain")
    columns = ("U transformation", "U constraint", "eps_j transf.", "eps_j constr.")
    print(f"{'structure':<22} {'axis':<8} " + " ".join(f"{c:>17}" for c in columns))
    for name, build in STRUCTURES.items():
        for axis, direction in AXES.items():
            unit = np.asarray(direction) / np.linalg.norm(direction)
            row = {}
            for method in METHODS:
                system = system_of(build(method))
                v = spin_velocity(system, unit, rate)
                tr = ancf.solve_dynamic(system, t_end, h, initial=(system.q0, v), output_times=np.linspace(0, t_end, 9))
                strain = max(
                    abs(s.force_strain) for k in range(len(tr.t)) for s in ancf.joint_sides(system, tr.q[k], tr.a[k])
                )
                row[method] = (tr.strain.max(), strain)
            T, C = row["transformation"], row["constraint"]
            print(f"{name:<22} {axis:<8} " + " ".join(f"{x:17.3e}" for x in (T[0], C[0], T[1], C[1])))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="angles 30, 90, 180 only, and no spins")
    a = ap.parse_args(argv)
    rotations([30, 90, 180] if a.quick else [0, 30, 60, 90, 120, 150, 180])
    if not a.quick:
        spins(rate=2.0, h=0.005)
    return 0


if __name__ == "__main__":
    sys.exit(main())
