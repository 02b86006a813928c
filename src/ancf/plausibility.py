"""Warnings about results that ran without error but may not mean what they seem: strains beyond
the linear material's range, joint strains whose two recoveries disagree beyond a mesh's error,
and energy that a conservative integration did not conserve.

Each check returns sentences for the command line and summary.json; none stops a run.
"""

import numpy as np

SMALL_STRAIN = 0.01  # beyond it the linear (Saint Venant-Kirchhoff) material is no longer a model of steel or aluminium
RECOVERIES_AGREE = 0.05  # relative difference of method C's two joint strains that a fine enough mesh stays under
ROUND_OFF_STRAIN = 1e-12  # strains below it are round-off (a structure at rest): nothing to compare
ENERGY_DRIFT = 1e-3  # relative change of the total energy that a conservative run (rho_inf = 1) stays under


def large_strains(results) -> list[str]:
    """Members whose axial strain at a sample point exceeds SMALL_STRAIN in magnitude."""
    out = []
    for name, values in results.members.items():
        strain = np.abs(values.strain)
        if strain.size and np.nanmax(strain) > SMALL_STRAIN:
            i, p = np.unravel_index(np.nanargmax(strain), strain.shape)
            out.append(
                f"member {name}: axial strain {values.strain[i, p]:.3g} at s = {values.s[p]:.4g} m "
                f"({_when(results, i)}), beyond {SMALL_STRAIN:.0%}: the linear material does not hold there"
            )
    return out


def disagreeing_joint_strains(results) -> list[str]:
    """Method-C joint sides whose kinematic and force-balance strains differ by more than
    RECOVERIES_AGREE of the joint's largest strain (method T's kinematic strain is wrong by design:
    not checked). A fine enough mesh brings the two together; the force-balance one is the one to use."""
    table, out = results.sides, []
    for j, method in enumerate(table.method):
        if method != "constraint":
            continue
        at_joint = table.joint == table.joint[j]
        scale = np.maximum(np.abs(table.force_strain[:, at_joint]).max(axis=1), ROUND_OFF_STRAIN)  # (k,)
        relative = np.abs(table.strain[:, j] - table.force_strain[:, j]) / scale
        if relative.size and relative.max() > RECOVERIES_AGREE:
            i = int(np.argmax(relative))
            out.append(
                f"joint {table.joint[j]} ({', '.join(f'{x:g}' for x in table.xy[j])}), member {table.member[j]} "
                f"{table.end[j]}: kinematic joint strain {table.strain[i, j]:.4g} and force-balance "
                f"{table.force_strain[i, j]:.4g} differ by {relative[i]:.0%} ({_when(results, i)}): the mesh "
                "is coarse for this joint; use the force-balance strain, or refine the members"
            )
    return out


def energy_drift(results, rho_inf: float) -> list[str]:
    """A dynamic run's total energy less the work of the loads and drives changing by more than
    ENERGY_DRIFT of the energy scale: either way for rho_inf = 1 (conservative), growing for
    rho_inf < 1 (which only dissipates)."""
    if results.kind != "dynamic" or len(results.t) < 2:
        return []
    total = results.kinetic + results.strain + results.potential - results.work  # less the work done on it
    parts = (results.kinetic, results.strain, results.potential, results.work)
    scale = np.max(sum(np.abs(part) for part in parts))
    if not scale > 0:
        return []
    change = (total - total[0]) / scale
    worst = int(np.argmax(np.abs(change) if rho_inf >= 1.0 else change))
    if abs(change[worst]) > ENERGY_DRIFT and (rho_inf >= 1.0 or change[worst] > 0):
        kind = "conservative" if rho_inf >= 1.0 else f"dissipative (rho_inf = {rho_inf:g})"
        return [
            f"the total energy changed by {change[worst]:+.2%} of its scale by t = {results.t[worst]:.4g} s in a "
            f"{kind} integration: reduce the step"
        ]
    return []


def plausibility_warnings(results, rho_inf: float | None = None) -> list[str]:
    """All the warnings above for a Results (rho_inf: the dynamic analysis's, for the energy check)."""
    warnings = large_strains(results) + disagreeing_joint_strains(results)
    if rho_inf is not None:
        warnings += energy_drift(results, rho_inf)
    return warnings


def _when(results, i: int) -> str:
    return f"t = {results.t[i]:.4g} s" if results.kind == "dynamic" else f"load factor {results.t[i]:g}"
