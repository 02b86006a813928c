"""Results of one analysis at its output instants: post-processing, results.h5 and summary.json.

The file layouts are documented in docs/model-file.md ("Output files"). Section values along the
members are given at the points where they are meaningful: the element ends and the points of
the axial rule (ancf.post.sample_points); positions for drawing the shape also at evenly spaced
points (SHAPE_POINTS_PER_ELEMENT).
"""

import json
import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import ancf
from ancf.post import JointSideTable, SectionValues, joint_side_table, member_nodes, member_values, sample_points
from ancf.solution import Trajectory
from ancf.solvers.modal import Modes
from ancf.solvers.static import StaticSolution
from ancf.system import System

FORMAT = "ancf-results"
FORMAT_VERSION = 3
SHAPE_POINTS_PER_ELEMENT = 8
UNITS = {
    "time": "s", "q": "m or 1", "v": "m/s or 1/s", "a": "m/s^2 or 1/s^2", "lam": "N or N m", "constraint_residual": "1",
    "strain": "1", "s": "m", "position": "m",
    "reference_position": "m", "curvature": "1/m", "axial_force": "N", "moment": "N m", "force_strain": "1",
    "force_axial": "N", "force": "N", "xy": "m", "node_coordinates": "m or 1", "node_reference": "m or 1",
    "omega": "rad/s", "frequency": "Hz", "omega_squared": "rad^2/s^2", "mode_displacement": "1",
}  # fmt: skip


def _reasons(reductions) -> str:
    """Why steps were halved, each reason with its count: "2 x the step raises the total energy"."""
    counts = Counter(why for _, _, why in reductions)
    return "; ".join(f"{count} x {why}" for why, count in counts.most_common())


@dataclass
class Results:
    """States at the output instants with their post-processed values and the run's statistics.

    For a static analysis there is one instant, the final state, and `t` holds its load factor 1;
    for a modal one, the state the modes are about (the reference or a static equilibrium), with
    the modes.
    """

    system: System
    kind: str  # "static" or "dynamic"
    t: np.ndarray  # (k,)
    q: np.ndarray  # (k, n)
    v: np.ndarray
    a: np.ndarray
    lam: np.ndarray  # (k, m)
    kinetic: np.ndarray  # (k,)
    strain: np.ndarray
    potential: np.ndarray
    constraint_residual: np.ndarray
    statistics: dict
    modes: Modes | None = None
    work: np.ndarray | None = None  # (k,) of the time-varying loads, the moments and the drives since t = 0 (None: 0)
    at_time: float = 0.0  # a static or modal state's time (of the load amplitudes and the drives' motion)
    members: dict[str, SectionValues] = field(init=False)  # at each member's sample points, arrays (k, p)
    shapes: dict[str, SectionValues] = field(init=False)  # at evenly spaced points, for drawing, (k, p)
    sides: JointSideTable = field(init=False)  # every joint side, values (k, j)
    mode_displacements: dict[str, np.ndarray] = field(init=False)  # at the shape's points, (modes, p, 2)
    amplitudes: dict[str, np.ndarray] = field(init=False)  # (k,) of every load with one, by its model-file key
    applied_moments: np.ndarray = field(
        init=False
    )  # (k, moment loads) [N m], amplitudes included ((k, loads, 3) in space)
    drive_force: np.ndarray = field(init=False)  # (k, drives, d) [N]: each drive's reaction on the structure
    drive_moment: np.ndarray = field(init=False)  # (k, drives) [N m], the moment it applies; in space (k, drives, 3)

    def __post_init__(self):
        s = self.system
        if self.work is None:
            self.work = np.zeros(len(self.t))
        self._loads_and_drives()
        self.members, self.shapes = {}, {}
        for m in s.structure.members:
            self.members[m.name] = member_values(s, self.q, m.name, sample_points(s, m.name))
            dense = np.linspace(0.0, m.length, m.elements * SHAPE_POINTS_PER_ELEMENT + 1)
            self.shapes[m.name] = member_values(s, self.q, m.name, dense)
        dynamic = self.kind == "dynamic"
        self.sides = joint_side_table(s, self.q, self.a if dynamic else None, self.t if dynamic else self.at_time)
        self.mode_displacements = {} if self.modes is None else self._mode_displacements()

    def _loads_and_drives(self) -> None:
        """The load amplitudes, the moments applied and the drives' reactions at the instants (a
        static or modal state: at its time)."""
        s, structure = self.system, self.system.structure
        t = self.t if self.kind == "dynamic" else np.full(len(self.t), self.at_time)
        keyed = [("loads.gravity", structure.gravity_amplitude)]
        for key, loads in (("point", structure.point_loads), ("distributed", structure.distributed_loads)):
            keyed += [(f"loads.{key}[{i}]", load.amplitude) for i, load in enumerate(loads)]
        keyed += [(f"loads.moment[{i}]", load.amplitude) for i, load in enumerate(structure.moments)]
        self.amplitudes = {key: f(t)[0] for key, f in keyed if f is not None}
        self.applied_moments = np.zeros((len(t), len(structure.moments)) + (() if s.structure.dimension == 2 else (3,)))
        for j, m in enumerate(structure.moments):
            amplitude = np.ones(len(t)) if m.amplitude is None else m.amplitude(t)[0]
            self.applied_moments[:, j] = np.multiply.outer(amplitude, m.moment)
        self.drive_force, self.drive_moment = drive_reactions(s, self.q, self.lam, t)

    def _mode_displacements(self) -> dict[str, np.ndarray]:
        """Each mode's displacements of the shape's points, scaled so that the largest of the
        structure is 1 (positions are linear in the coordinates, so they are exact)."""
        s, shapes = self.system, self.modes.shapes.T  # (modes, n)
        moved = {name: member_values(s, self.q[0] + shapes, name, v.s).position for name, v in self.shapes.items()}
        u = {name: moved[name] - self.shapes[name].position[0] for name in moved}
        largest = np.max([np.linalg.norm(d, axis=-1).max(axis=-1) for d in u.values()], axis=0)  # (modes,)
        return {name: d / largest[:, None, None] for name, d in u.items()}

    @classmethod
    def _one_state(
        cls, system: System, kind: str, load_factor: float, q, lam, statistics, modes=None, time: float = 0.0
    ) -> "Results":
        """Results of one state at rest at `time`: a static equilibrium, or the state the modes are about."""
        zero = np.zeros((1, system.n))
        return cls(
            system,
            kind,
            t=np.array([load_factor]),
            q=q[None],
            v=zero,
            a=zero,
            lam=lam[None],
            kinetic=np.zeros(1),
            strain=np.array([system.energies(q, np.zeros_like(q))[1]]),
            potential=np.array([-load_factor * system.external_force @ q]),
            constraint_residual=np.array([system.constraint_violation(q, time)]),
            statistics=statistics,
            modes=modes,
            at_time=time,
        )

    @staticmethod
    def _static_statistics(sol: StaticSolution, wall_time: float) -> dict:
        return {
            "load_steps": len(sol.steps),
            "newton_iterations": sol.newton_iterations,
            "bisections": sol.bisections,
            "perturbed_pivots": sol.perturbed_pivots,
            "wall_time_s": wall_time,
        }

    @classmethod
    def from_static(cls, sol: StaticSolution, wall_time: float = float("nan")) -> "Results":
        """The final state of a static solution (zero velocities and accelerations)."""
        statistics = cls._static_statistics(sol, wall_time)
        return cls._one_state(sol.system, "static", 1.0, sol.q, sol.lam, statistics, time=sol.time)

    @classmethod
    def from_modes(cls, modes: Modes, system: System, wall_time: float = float("nan")) -> "Results":
        """Linear modes with the state they are about: the static equilibrium modes.about (load
        factor 1), or the undeformed reference state (load factor 0)."""
        statistics = {"modes": len(modes.omega), "wall_time_s": wall_time}
        if modes.about is None:
            return cls._one_state(system, "modal", 0.0, system.q0, np.zeros(system.m), statistics, modes)
        statistics = cls._static_statistics(modes.about, wall_time) | statistics
        about = modes.about
        return cls._one_state(system, "modal", 1.0, about.q, about.lam, statistics, modes, time=about.time)

    @classmethod
    def from_trajectory(cls, traj: Trajectory, wall_time: float = float("nan")) -> "Results":
        """The output instants of a dynamic solution."""
        return cls(
            traj.system,
            "dynamic",
            t=traj.t,
            q=traj.q,
            v=traj.v,
            a=traj.a,
            lam=traj.lam,
            kinetic=traj.kinetic,
            strain=traj.strain,
            potential=traj.potential,
            constraint_residual=traj.constraint_residual,
            work=traj.work,
            statistics={
                "steps": traj.n_steps,
                "newton_iterations": traj.n_iterations,
                "step_reductions": traj.n_step_reductions,
                "step_reductions_why": _reasons(traj.reductions),
                "factorizations": traj.n_factorizations,
                "perturbed_pivots": traj.perturbed_pivots,
                "wall_time_s": wall_time,
            },
        )

    def reference_position(self, member: str, s: np.ndarray) -> np.ndarray:
        """Undeformed positions (p, 2) of the points at arc lengths s of a member."""
        m = self.system.structure.member(member)
        return np.array(m.start) + np.outer(s, m.direction)

    def node_coordinates(self, member: str) -> np.ndarray:
        """The coordinates of a member's mesh nodes at every instant, (k, nodes, coordinates per node)."""
        return member_nodes(self.system, self.q, member)


def drive_reactions(system: System, q: np.ndarray, lam: np.ndarray, t=0.0) -> tuple[np.ndarray, np.ndarray]:
    """Each drive's reaction force (k, drives, d) and moment on the structure at states q (k, n) with
    multipliers lam (k, m) at the times t: in the plane the reactions of its x and y rows and the sum
    of its slope-angle rows' moments (k, drives); in space the sums of its position rows' force
    vectors and of its direction rows' moment vectors (k, drives, 3) (the kinds' reactions)."""
    d, k = system.drives, q.shape[0]
    first = d.index[0] if len(d.index) else 0
    if system.structure.dimension == 3:
        reactions = d.reactions(q, lam, t).reshape(k, len(d.index), 3)
        force, moment = np.zeros((k, len(system.drive_rows), 3)), np.zeros((k, len(system.drive_rows), 3))
        for i, rows in enumerate(system.drive_rows):
            force[:, i] = reactions[:, rows[:3] - first].sum(axis=1)
            moment[:, i] = reactions[:, rows[3:] - first].sum(axis=1)  # the direction rows (none when pinned)
        return force, moment
    force, moment = np.zeros((k, len(system.drive_rows), 2)), np.zeros((k, len(system.drive_rows)))
    reactions = d.reactions(q, lam).reshape(k, len(d.index))
    for i, rows in enumerate(system.drive_rows):
        force[:, i] = reactions[:, rows[:2] - first]
        moment[:, i] = reactions[:, rows[2:] - first].sum(axis=1)  # the slope-angle rows (none when pinned)
    return force, moment


def _coordinates(point) -> dict[str, float]:
    """A point's coordinates under the keys x, y (and z in space)."""
    return {axis: float(x) for axis, x in zip("xyz", point)}


def _joint_sides_json(table: JointSideTable, i: int) -> list[dict]:
    return [
        {
            "joint": d.joint,
            **_coordinates(d.xy),
            "method": d.method,
            "member": d.member,
            "end": d.end,
            "force_strain": d.force_strain,
            "strain": d.strain,
            "force_axial": d.force_axial,
            "curvature": d.curvature,
            "moment": d.moment,
            "force": list(d.force),
        }  # fmt: skip
        for d in table.at(i)
    ]


def _output_json(results: Results, i: int) -> dict:
    """One output instant of summary.json: energies, work, load amplitudes, moments, drives, joint sides."""
    structure = results.system.structure
    out = {
        "time": float(results.t[i]),
        "energy": {name: float(getattr(results, name)[i]) for name in ("kinetic", "strain", "potential", "work")},
        "load_amplitudes": {key: float(a[i]) for key, a in results.amplitudes.items()},
        "moments": [
            {**_coordinates(m.point), "moment": results.applied_moments[i, j].tolist()}
            for j, m in enumerate(structure.moments)
        ],
        "drives": [
            {
                **_coordinates(d.point),
                "force": results.drive_force[i, j].tolist(),
                "moment": results.drive_moment[i, j].tolist(),
            }  # fmt: skip
            for j, d in enumerate(structure.drives)
        ],
        "joint_sides": _joint_sides_json(results.sides, i),
    }
    return out


def write_summary(results: Results, model, path: Path, files=(), incomplete: str | None = None, warnings=()) -> None:
    """summary.json: the model, the analysis settings, run statistics and joint-side values per instant.

    files: what `ancf run` wrote in the directory (its manifest: a later run replaces just those);
    incomplete: why the run stopped early, if it did (the outputs are those reached before);
    warnings: about the model and the results (ancf.plausibility), as told on the command line."""
    s = results.system
    summary = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "ancf_version": ancf.__version__,
        "complete": incomplete is None,
        **({} if incomplete is None else {"error": incomplete}),
        "files": list(files),
        "warnings": list(warnings),
        "model": {
            "file": str(model.path),
            "name": model.name,
            "description": model.description,
            "integration": s.integration,
            "joint_method": s.structure.joint_method,
            "members": [m.name for m in s.structure.members],
            "coordinates": s.n,
            "multipliers": s.m,
            "linear_solver": s.linear_solver().describe(),
            "linear_solver_reason": s.linear_solver().reason,
        },
        "analysis": model.analysis.settings(),
        "statistics": results.statistics,
        "joint_strain": "force_strain is the joint strain to use (from the joint's force balance, right for "
        "every joint method); strain is the kinematic one, from the end node's slope",
        "drive_reaction": "force [N] and moment [N m] that each drive applies to the structure",
        "outputs": [_output_json(results, i) for i in range(len(results.t))],
    }
    if results.modes is not None:
        summary["modes"] = [
            {"mode": i + 1, "frequency_hz": float(f), "omega_rad_s": float(w)}
            for i, (f, w) in enumerate(zip(results.modes.frequency, results.modes.omega))
        ]
    path.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")


def is_results_dir(path: Path) -> bool:
    """Whether path is a directory written by `ancf run` (its summary.json says so)."""
    try:
        return json.loads((path / "summary.json").read_text(encoding="utf-8")).get("format") == FORMAT
    except (OSError, ValueError, AttributeError):
        return False


def write_hdf5(results: Results, model, path: Path) -> None:
    """results.h5: time series of coordinates, energies, multipliers and section values, compressed,
    with units; `model` (an ancf.io.Model, or None) adds the model file's name, text and settings."""
    import h5py

    s = results.system
    with h5py.File(path, "w") as f:

        def put(group, name, data, units=None):
            data = np.asarray(data)
            big = data.size > 1024
            d = group.create_dataset(
                name, data=data, compression="gzip" if big else None, compression_opts=1 if big else None,
                shuffle=big, chunks=True if big else None,
            )  # fmt: skip
            units = units or UNITS.get(name)
            if units is not None:
                d.attrs["units"] = units
            return d

        f.attrs.update(
            format=FORMAT,
            format_version=FORMAT_VERSION,
            ancf_version=ancf.__version__,
            analysis=results.kind,
            integration=s.integration,
            joint_method=s.structure.joint_method,
            linear_solver=s.linear_solver().describe(),
        )
        if model is not None:
            f.attrs.update(model_name=model.name, model_file=str(model.path))
            f.attrs["model_source"] = model.source
            f.create_group("analysis").attrs.update(
                {k: v for k, v in model.analysis.settings().items() if v is not None}
            )
        put(f, "time", results.t)
        for name in ("q", "v", "a", "lam", "constraint_residual"):
            put(f, name, getattr(results, name))
        energy = f.create_group("energy")
        for name in ("kinetic", "strain", "potential", "work"):
            put(energy, name, getattr(results, name), units="J")
        put(energy, "total", results.kinetic + results.strain + results.potential - results.work, units="J")
        energy.attrs["total"] = "kinetic + strain + potential - work: constant in a conservative run (rho_inf = 1)"
        structure = s.structure
        loads = f.create_group("loads")
        for key, amplitude in results.amplitudes.items():
            put(loads, key.removeprefix("loads."), amplitude, units="1")
        if structure.moments:
            put(loads, "moment_xy", np.array([m.point for m in structure.moments]), units="m")
            put(loads, "moment", results.applied_moments, units="N m")
        if structure.drives:
            drives = f.create_group("drives")
            put(drives, "xy", np.array([d.point for d in structure.drives]), units="m")
            drives.attrs["kind"] = [d.kind for d in structure.drives]
            put(drives, "force", results.drive_force, units="N")
            put(drives, "moment", results.drive_moment, units="N m")
        members = f.create_group("members")
        for i, m in enumerate(s.structure.members):
            g = members.create_group(m.name)
            g.attrs.update(
                index=i, kind=m.kind, length=m.length, elements=m.elements, EA=m.EA, EI=m.EI, start=m.start, end=m.end
            )
            put(g, "node_coordinates", results.node_coordinates(m.name)).attrs["blocks"] = [
                f"{b.name}:{b.size}" for b in m.element_type.blocks
            ]
            put(g, "node_reference", member_nodes(s, s.q0, m.name))
            values = results.members[m.name]
            put(g, "s", values.s)
            put(g, "reference_position", results.reference_position(m.name, values.s))
            for name in ("position", "strain", "curvature", "axial_force", "moment"):
                put(g, name, getattr(values, name))
            shape = g.create_group("shape")
            put(shape, "s", results.shapes[m.name].s)
            put(shape, "reference_position", results.reference_position(m.name, results.shapes[m.name].s))
            put(shape, "position", results.shapes[m.name].position)
            if results.modes is not None:
                put(shape, "mode_displacement", results.mode_displacements[m.name]).attrs["scale"] = (
                    "each mode's largest displacement of the structure is 1"
                )
        sides = f.create_group("joint_sides")
        table = results.sides
        put(sides, "joint", table.joint)
        put(sides, "xy", table.xy)
        sides.attrs.update(member=table.member, end=table.end, method=table.method)
        for name in ("force_strain", "strain", "force_axial", "curvature", "moment", "force"):
            put(sides, name, getattr(table, name))
        if results.modes is not None:
            modes = f.create_group("modes")
            modes.attrs["about"] = "reference" if results.modes.about is None else "static"
            put(modes, "omega", results.modes.omega)
            put(modes, "frequency", results.modes.frequency)
            w2 = results.modes.omega_squared
            put(modes, "omega_squared", results.modes.omega**2 if w2 is None else w2)
            put(modes, "shapes", results.modes.shapes.T).attrs["normalization"] = (
                "mass-orthonormal, reduced coordinates"
            )
        f.create_group("statistics").attrs.update(results.statistics)


def save(solution, path) -> Path:
    """Write the results of an analysis run from Python (a Trajectory, a StaticSolution or Results;
    modes as Results.from_modes(modes, system))
    to the HDF5 file `path`, the layout of `ancf run`'s results.h5 without the model file's data.
    The file is written beside `path` and renamed when complete: an existing file is replaced only
    by a whole one."""
    if isinstance(solution, Trajectory):
        solution = Results.from_trajectory(solution)
    elif isinstance(solution, StaticSolution):
        solution = Results.from_static(solution)
    elif not isinstance(solution, Results):
        raise TypeError(f"save takes a Trajectory, a StaticSolution or Results, got {type(solution).__name__}")
    path = Path(path)
    partial = path.with_name(f".{path.name}.partial")
    try:
        write_hdf5(solution, None, partial)
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)
    return path
