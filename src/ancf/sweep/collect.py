"""What a sweep collects from each run, as named numbers: the columns of its table.

Column names (t: an instant of `times`, or "end" for the last output instant):
  strain[MEMBER.END]@t, force_strain[MEMBER.END]@t   a joint side's strain, kinematic and force balance
  x[X,Y]@t, y[X,Y]@t                                 position of the mesh node at the undeformed point (X, Y)
  kinetic_energy, strain_energy, potential_energy, total_energy   at the last output instant
  frequency[K]                                       mode K (from 1) of a modal analysis, Hz
  the run's statistics under their summary.json names (steps, newton_iterations, wall_time_s, compile_time_s, ...)
"""

from dataclasses import dataclass

SAME_INSTANT = 1e-9  # relative: an output instant this close to an asked time is that time


@dataclass(frozen=True)
class Collect:
    """The quantities to collect: at the output instants `times` (None: the last one), the joint
    sides' strains and the positions of `points`; at the end the energies; the run's statistics;
    a modal analysis's frequencies."""

    times: tuple[float, ...] | None = None
    joint_strains: bool = True
    points: tuple[tuple[float, ...], ...] = ()  # [x, y], or [x, y, z] in space
    energies: bool = True
    statistics: bool = True
    frequencies: bool = True


def collected_values(results, collect: Collect) -> dict[str, float]:
    """The quantities `collect` asks for, from the Results of one run, by column name."""
    from ancf.post import point_position

    values: dict[str, float] = {}
    instants = [(len(results.t) - 1, "end")] if collect.times is None else [_instant(results, t) for t in collect.times]
    sides = results.sides
    for i, at in instants:
        if collect.joint_strains:
            for j, (member, end) in enumerate(zip(sides.member, sides.end)):
                values[f"strain[{member}.{end}]@{at}"] = float(sides.strain[i, j])
                values[f"force_strain[{member}.{end}]@{at}"] = float(sides.force_strain[i, j])
        for point in collect.points:
            where = ",".join(f"{c:g}" for c in point)
            for axis, value in zip("xyz", point_position(results.system, results.q[i], point)):
                values[f"{axis}[{where}]@{at}"] = float(value)
    if collect.energies:
        kinetic, strain, potential = (float(e[-1]) for e in (results.kinetic, results.strain, results.potential))
        values.update(
            kinetic_energy=kinetic, strain_energy=strain, potential_energy=potential,
            total_energy=kinetic + strain + potential,
        )  # fmt: skip
    if collect.frequencies and results.modes is not None:
        values.update({f"frequency[{k}]": float(f) for k, f in enumerate(results.modes.frequency, start=1)})
    if collect.statistics:
        values.update(results.statistics)
    return values


def _instant(results, t: float) -> tuple[int, str]:
    """The index of the output instant t and its label in the column names."""
    i = int(abs(results.t - t).argmin())
    if abs(results.t[i] - t) > SAME_INSTANT * max(1.0, abs(t)):
        shown = ", ".join(f"{u:g}" for u in results.t[:5]) + (", ..." if len(results.t) > 5 else "")
        raise ValueError(f"collect.times: {t:g} is not an output instant of this run (they are {shown})")
    return i, f"{t:.12g}"
