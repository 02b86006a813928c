"""Figures of a results.h5 file: strain and curvature along the members, deformed shape, energies.

The strain and curvature are drawn at the members' sample points (the element ends and the axial
rule's points, where the axial strain is meaningful), the shape through evenly spaced points."""

from pathlib import Path

import numpy as np

from ancf.io.results import FORMAT

MAX_CURVES = 8
MAX_MODES = 6
MODE_AMPLITUDE = 0.1  # drawn largest mode displacement, a fraction of the structure's size
PERSPECTIVE_REACH = 1e150  # [m] the farthest coordinate a perspective view projects (it squares them)


def _instants(n: int) -> list[int]:
    """At most MAX_CURVES output instants, evenly spread, the last one included."""
    return sorted({int(round(x)) for x in np.linspace(0, n - 1, min(n, MAX_CURVES))})


def _label(f, i: int) -> str:
    t = f["time"][i]
    return f"t = {t:g} s" if f.attrs["analysis"] == "dynamic" else f"load factor {t:g}"


def _axes(fig, rows: int, columns: int, index: int, space: bool):
    """A subplot for a shape: a 3D one for a structure in space."""
    return fig.add_subplot(rows, columns, index, projection="3d" if space else None)


def check_perspective(points: np.ndarray) -> None:
    """Refuse points in space beyond PERSPECTIVE_REACH (a shape magnified too much): matplotlib's
    projection of them overflows."""
    reach = np.abs(points).max(initial=0.0)
    if reach > PERSPECTIVE_REACH:
        raise ValueError(
            f"the magnified shape reaches {reach:.3g} m, beyond the {PERSPECTIVE_REACH:g} m a perspective view "
            "can draw: give a smaller scale"
        )


def _frame_shape(ax, points: np.ndarray, axes_of=(0, 1)) -> None:
    """Equal scales on every axis, labelled with the coordinates shown (axes_of: which two, None
    for a perspective view in space): a flat view an equal aspect, a perspective a box shaped like
    the points' extent (its thin sides at least a tenth of the longest)."""
    names = "xyz"
    if axes_of is not None and points.shape[1] == 2:
        ax.set_xlabel(f"{names[axes_of[0]]} [m]")
        ax.set_ylabel(f"{names[axes_of[1]]} [m]")
        ax.set_aspect("equal")
        return
    check_perspective(points)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    extent = np.ptp(points, axis=0)
    ax.set_box_aspect(np.maximum(extent, 0.1 * extent.max()))


def open_results(results_file: Path):
    """The results file opened for reading (an h5py.File); ValueError if it is not one of ours."""
    import h5py

    try:
        f = h5py.File(results_file, "r")
    except OSError as err:
        raise ValueError(f"{results_file}: cannot open as HDF5 ({err})") from None
    if f.attrs.get("format") != FORMAT or "members" not in f:
        f.close()
        raise ValueError(f"{results_file}: not a results file written by 'ancf run' or ancf.save")
    return f


def write_figures(results_file: Path, out: Path, scale: float = 1.0) -> list[Path]:
    """Write strain.png, shape.png, energy.png and loads.png (dynamic, two or more instants; loads.png
    with load amplitudes, moments or drives) and modes.png (modal) to out; return the paths."""
    import matplotlib.pyplot as plt

    with open_results(results_file) as f:
        out.mkdir(parents=True, exist_ok=True)
        title = str(f.attrs.get("model_name", Path(results_file).stem))
        members = sorted(f["members"], key=lambda name: f["members"][name].attrs["index"])
        shown = _instants(len(f["time"]))
        written = []

        if not _at_the_reference(f, members):  # a modal analysis about the reference: nothing to draw
            written += _state_figures(f, members, shown, title, out, scale)
        if f.attrs["analysis"] == "dynamic" and len(f["time"]) >= 2:
            fig, ax = plt.subplots(figsize=(6, 4))
            few = len(f["time"]) <= 20  # output instants only: no line that suggests values in between
            for name in ("kinetic", "strain", "potential", "work", "total"):
                if name in f["energy"]:  # (work: since results format 3)
                    ax.plot(f["time"][:], f["energy"][name][:], "o" if few else "-", label=name)
            ax.set_xlabel("t [s]")
            ax.set_ylabel("energy [J]")
            ax.set_title(title)
            ax.legend(fontsize="small")
            fig.tight_layout()
            written.append(out / "energy.png")
            fig.savefig(written[-1], dpi=120)
            plt.close(fig)
            if ("loads" in f and len(f["loads"])) or "drives" in f:
                written.append(_loads_and_drives_figure(f, title, out / "loads.png"))
        if "modes" in f:
            written.append(_modes_figure(f, members, title, out / "modes.png"))
    return written


def _loads_and_drives_figure(f, title: str, path: Path) -> Path:
    """The load amplitudes, the applied moments and the drives' reaction forces and moments against time."""
    import matplotlib.pyplot as plt

    t = f["time"][:]
    loads, drives = f["loads"], f.get("drives")
    panels = [("amplitudes", "load amplitude")] if any(k not in ("moment", "moment_xy") for k in loads) else []
    panels += [("moment", "applied moment [N m]")] if "moment" in loads else []
    panels += [("force", "drive reaction [N]"), ("drive moment", "drive moment [N m]")] if drives else []
    fig, axes = plt.subplots(len(panels), 1, figsize=(6.5, 2.4 * len(panels)), sharex=True, layout="constrained")
    for ax, (panel, label) in zip(np.atleast_1d(axes), panels):
        if panel == "amplitudes":
            for key in loads:
                if key not in ("moment", "moment_xy"):
                    ax.plot(t, loads[key][:], label=f"loads.{key}")
        elif panel == "moment":
            for j, point in enumerate(loads["moment_xy"][:]):
                _components(ax, t, loads["moment"][:, j], f"moment at {_point(point)}")
        else:
            for j, point in enumerate(drives["xy"][:]):
                at = f"drive at {_point(point)}"
                if panel == "force":
                    _components(ax, t, drives["force"][:, j], at)
                else:
                    _components(ax, t, drives["moment"][:, j], at)
        ax.set_ylabel(label)
        ax.legend(fontsize="small")
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _point(p) -> str:
    return "(" + ", ".join(f"{x:g}" for x in p) + ")"


def _components(ax, t, values: np.ndarray, label: str) -> None:
    """Curves of a quantity against time: one for a number (k,), one per component x, y(, z) for a vector (k, d)."""
    if values.ndim == 1:
        ax.plot(t, values, label=label)
        return
    for c in range(values.shape[1]):
        ax.plot(t, values[:, c], label=f"{label}, {'xyz'[c]}")


def _modes_figure(f, members: list[str], title: str, path: Path) -> Path:
    """The first MAX_MODES mode shapes, each over the state the modes are about."""
    import matplotlib.pyplot as plt

    frequency = f["modes"]["frequency"][:]
    count = min(len(frequency), MAX_MODES)
    shapes = [f["members"][name]["shape"] for name in members]
    ref = np.vstack([g["reference_position"][:] for g in shapes])
    amplitude = MODE_AMPLITUDE * np.ptp(ref, axis=0).max()
    columns = min(count, 3)
    rows = -(-count // columns)
    fig = plt.figure(figsize=(4 * columns, 3.6 * rows), layout="constrained")
    for k in range(count):
        ax = _axes(fig, rows, columns, k + 1, ref.shape[1] == 3)
        drawn = []
        for g in shapes:
            base = g["position"][0]
            moved = base + amplitude * g["mode_displacement"][k]
            ax.plot(*base.T, "k--", lw=0.8)
            ax.plot(*moved.T, color="C0")
            drawn += [base, moved]
        _frame_shape(ax, np.vstack(drawn), None if ref.shape[1] == 3 else (0, 1))
        ax.set_title(f"mode {k + 1}: {frequency[k]:.4g} Hz")
    fig.suptitle(f"{title}: mode shapes (dashed: the state they are about)")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


COLUMNS = 3  # members side by side in strain.png; more go on further rows


def _at_the_reference(f, members: list[str]) -> bool:
    """Whether a modal analysis's only state is the undeformed reference (its strain and shape are zero)."""
    if f.attrs["analysis"] != "modal":
        return False
    shapes = [f["members"][name]["shape"] for name in members]
    return all(np.array_equal(g["position"][0], g["reference_position"][:]) for g in shapes)


def _readable(ax) -> None:
    """Values as they are (no offset like 1e-11 + 1.133e-6) on an axis that shows zero: round-off and
    a small variation of a large value stay small on it."""
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.axhline(0.0, color="0.75", lw=0.6, zorder=0)


def _state_figures(f, members: list[str], shown: list[int], title: str, out: Path, scale: float) -> list[Path]:
    """strain.png (axial strain and curvature along every member, COLUMNS members a row) and shape.png."""
    import matplotlib.pyplot as plt

    written = []
    columns = min(len(members), COLUMNS)
    rows = -(-len(members) // columns)
    fig, grid = plt.subplots(
        2 * rows, columns, figsize=(4.5 * columns, 3.25 * 2 * rows), squeeze=False, layout="constrained"
    )
    sides = f["joint_sides"]
    side_member, side_end = list(sides.attrs["member"]), list(sides.attrs["end"])
    space = f["members"][members[0]]["shape"]["reference_position"].shape[-1] == 3
    for k in range(len(members), rows * columns):  # the empty places of the last row
        grid[2 * (k // columns), k % columns].set_visible(False)
        grid[2 * (k // columns) + 1, k % columns].set_visible(False)
    for k, name in enumerate(members):
        axes = grid[2 * (k // columns) : 2 * (k // columns) + 2, k % columns]
        g = f["members"][name]
        length = g.attrs["length"]
        ends = [
            (j, 0.0 if e == "start" else length) for j, (m, e) in enumerate(zip(side_member, side_end)) if m == name
        ]
        for n, i in enumerate(shown):
            axes[0].plot(g["s"][:], g["strain"][i], ".-", color=f"C{n}", label=_label(f, i))
            curvature = g["curvature"][i]  # in space a vector: its length is drawn
            curvature = np.linalg.norm(curvature, axis=-1) if curvature.ndim == 2 else curvature
            axes[1].plot(g["s"][:], curvature, ".-", color=f"C{n}")
            for j, s in ends:  # the joint strain to use, at the member's end
                axes[0].plot(
                    s, sides["force_strain"][i, j], "D", mfc="none", ms=8, color=f"C{n}",
                    label="force-balance joint strain" if n == 0 else None,
                )  # fmt: skip
        axes[0].set_title(f"member {name}")
        axes[1].set_xlabel("arc length s [m]")
    for ax in grid[0::2, 0]:
        ax.set_ylabel("axial strain")
    for ax in grid[1::2, 0]:
        ax.set_ylabel("curvature |kappa| [1/m]" if space else "curvature [1/m]")
    for ax in grid.ravel():
        _readable(ax)
    fig.suptitle(title)
    handles = {}
    for ax in grid[0::2].ravel():
        handles.update(zip(*reversed(ax.get_legend_handles_labels())))
    fig.legend(handles.values(), handles.keys(), loc="outside lower center", ncols=4, fontsize="small")
    written.append(out / "strain.png")
    fig.savefig(written[-1], dpi=120)
    plt.close(fig)

    # in the plane one view; in space the three orthographic views and a perspective one
    views = [(0, 1)] if not space else [(0, 1), (0, 2), (1, 2), None]
    fig = plt.figure(figsize=(6, 5.5) if not space else (10, 9), layout="constrained")
    for v, axes_of in enumerate(views):
        ax = _axes(fig, 1 if not space else 2, 1 if not space else 2, v + 1, axes_of is None)
        drawn = []
        for k, name in enumerate(members):
            g = f["members"][name]["shape"]
            ref = g["reference_position"][:]
            seen = ref if axes_of is None else ref[:, axes_of]
            ax.plot(*seen.T, "k--", lw=0.8, label="undeformed" if k == 0 and v == 0 else None)
            drawn.append(seen)
            for j, i in enumerate(shown):
                p = ref + scale * (g["position"][i] - ref)
                p = p if axes_of is None else p[:, axes_of]
                ax.plot(*p.T, color=f"C{j}", label=_label(f, i) if k == 0 and v == 0 else None)
                drawn.append(p)
        _frame_shape(ax, np.vstack(drawn), axes_of)
    heading = title if scale == 1 else f"{title} (displacements x {scale:g})"
    fig.suptitle(heading) if space else ax.set_title(heading)
    fig.legend(loc="outside lower center", ncols=4, fontsize="small")  # beside the structure, not over it
    written.append(out / "shape.png")
    fig.savefig(written[-1], dpi=120)
    plt.close(fig)

    return written
