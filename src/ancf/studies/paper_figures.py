"""Figures of the reference study (PNG, matplotlib with the Agg back-end, imported lazily)."""

from pathlib import Path

import numpy as np

from ancf.studies.benchmarks import FOLDED, STEPPED

SHORT = {"transformation": "T", "constraint": "C"}
MESH_COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _select(results, **kw):
    return [r for r in results if r.completed and all(getattr(r.case, k) == v for k, v in kw.items())]


def _values(results, attr):
    return sorted({getattr(r.case, attr) for r in results})


def _save(fig, out: Path, name: str, caption: str, figures: list) -> None:
    fig.savefig(out / name, dpi=110)
    _plt().close(fig)
    figures.append((name, caption))


def _profile_axes(ax, r, color, x_offset_bc, label, force_marks=True):
    p = r.profile
    if not p:
        return
    ax.plot(p["AB_s"], p["AB_strain"], ".-", color=color, lw=1.1, ms=3, label=label)
    ax.plot(x_offset_bc + p["BC_s"], p["BC_strain"], ".-", color=color, lw=1.1, ms=3)
    if force_marks:
        fl, fr = r.strain["force"]
        xb = STEPPED["L1"] if r.case.problem == "straight" else FOLDED["L1"]
        ax.plot([xb], [fl], "<", color=color, ms=5, mfc="none")
        ax.plot([x_offset_bc], [fr], ">", color=color, ms=5, mfc="none")


def straight_profiles(results, out: Path, figures: list, zoom: bool) -> None:
    """Fig. 6 (whole beam) or Fig. 7 (zoomed to 0.8-1.0 m): strain along the beam, per height and method."""
    plt = _plt()
    st = _select(results, problem="straight")
    for integ in _values(st, "integration"):
        sel = [r for r in st if r.case.integration == integ]
        heights = sorted(_values(sel, "H2"), reverse=True)
        methods = [m for m in ("transformation", "constraint") if _select(sel, method=m)]
        meshes = _values(sel, "elements")
        if not heights or not methods:
            continue
        fig, axes = plt.subplots(
            len(heights), len(methods), figsize=(5.2 * len(methods), 2.6 * len(heights)), squeeze=False
        )
        for i, H2 in enumerate(heights):
            for j, m in enumerate(methods):
                ax = axes[i, j]
                for k, n in enumerate(meshes):
                    for r in _select(sel, H2=H2, method=m, elements=n):
                        _profile_axes(ax, r, MESH_COLORS[k % len(MESH_COLORS)], STEPPED["L1"], f"{n} el.")
                ax.set_title(f"method {SHORT[m]}, H2 = {H2 * 1e3:g} mm", fontsize=9)
                if zoom:
                    ax.set_xlim(0.8, 1.0)
                    _autoscale_y(ax, 0.8, 1.0)
                ax.axvline(STEPPED["L1"], color="0.7", lw=0.6)
                ax.grid(alpha=0.3)
                ax.set_ylabel("axial strain")
                if i == len(heights) - 1:
                    ax.set_xlabel("x along the beam [m]")
                ax.legend(
                    *_with_markers(ax, [("<", "force balance, AB at B"), (">", "force balance, BC at B")]), fontsize=7
                )
        t = STEPPED["t_report"]
        kind = "zoomed to 0.8–1.0 m (the study's Fig. 7)" if zoom else "along the whole beam (the study's Fig. 6)"
        fig.suptitle(f"Stepped beam, neutral-axis strain at t = {t} s, {integ} integration", fontsize=10)
        fig.tight_layout()
        name = f"fig{7 if zoom else 6}_straight_strain{'_zoom' if zoom else ''}_{integ}.png"
        _save(
            fig,
            out,
            name,
            f"Stepped beam: kinematic axial strain {kind}, {integ} integration, at the element ends and "
            "the axial rule's points; open triangles: the force-balance strains at B (left and right side)",
            figures,
        )


def _with_markers(ax, markers) -> tuple[list, list]:
    """The axes' legend entries and, as entries of their own, the force-balance markers."""
    from matplotlib.lines import Line2D

    handles, labels = ax.get_legend_handles_labels()
    for marker, label in markers:
        handles.append(Line2D([], [], color="0.3", marker=marker, mfc="none", ls="none"))
        labels.append(label)
    return handles, labels


def _autoscale_y(ax, x0, x1):
    lo, hi = np.inf, -np.inf
    for line in ax.get_lines():
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        m = (x >= x0) & (x <= x1) & np.isfinite(y)
        if m.any():
            lo, hi = min(lo, y[m].min()), max(hi, y[m].max())
    if np.isfinite(lo) and np.isfinite(hi):
        pad = 0.08 * (hi - lo) if hi > lo else 1e-7
        ax.set_ylim(lo - pad, hi + pad)


def folded_profiles(results, out: Path, figures: list) -> None:
    """Fig. 9: strain over 0.20-0.25 m of AB and 0-0.05 m of BC, per joint angle, methods and meshes."""
    plt = _plt()
    fo = _select(results, problem="folded")
    for integ in _values(fo, "integration"):
        sel = [r for r in fo if r.case.integration == integ]
        angles = _values(sel, "angle")
        meshes = _values(sel, "elements")
        if not angles:
            continue
        fig, axes = plt.subplots(
            len(angles), 2, figsize=(10, 2.8 * len(angles) + 0.8), squeeze=False, layout="constrained"
        )
        for i, a in enumerate(angles):
            for k, n in enumerate(meshes):
                for m, style in (("transformation", "--"), ("constraint", "-")):
                    for r in _select(sel, angle=a, elements=n, method=m):
                        p, color = r.profile, MESH_COLORS[k % len(MESH_COLORS)]
                        if not p:
                            continue
                        lab = f"{SHORT[m]}, {n} el."
                        axes[i, 0].plot(p["AB_s"], p["AB_strain"], "." + style, color=color, lw=1.1, ms=3, label=lab)
                        axes[i, 1].plot(p["BC_s"], p["BC_strain"], "." + style, color=color, lw=1.1, ms=3, label=lab)
                        fl, fr = r.strain["force"]
                        mk = "o" if m == "constraint" else "s"
                        axes[i, 0].plot([FOLDED["L1"]], [fl], mk, color=color, ms=5, mfc="none")
                        axes[i, 1].plot([0.0], [fr], mk, color=color, ms=5, mfc="none")
            for j, (x0, x1, what) in enumerate(((0.20, 0.25, "AB"), (0.0, 0.05, "BC"))):
                ax = axes[i, j]
                ax.set_xlim(x0, x1)
                _autoscale_y(ax, x0, x1)
                ax.grid(alpha=0.3)
                ax.set_title(f"joint angle {a:+g}°, member {what}", fontsize=9)
                ax.set_xlabel(f"arc length along {what} [m]")
                ax.set_ylabel("axial strain")
        markers = [("o", "force balance, C"), ("s", "force balance, T")]
        fig.legend(*_with_markers(axes[0, 0], markers), loc="outside lower center", ncols=4, fontsize=7)
        fig.suptitle(
            f"Folded beam, neutral-axis strain at t = {FOLDED['t_report']} s, {integ} integration", fontsize=10
        )
        _save(
            fig,
            out,
            f"fig9_folded_strain_zoom_{integ}.png",
            f"Folded beam: kinematic axial strain near B (the study's Fig. 9), {integ} integration; T dashed, "
            "C solid; open markers: force-balance strains at B",
            figures,
        )


def _representative(sel, **kw):
    """The run with the most elements among lobatto runs matching kw (fallback: any integration)."""
    for integ in ("lobatto", "gauss"):
        c = [r for r in _select(sel, integration=integ, **kw) if r.shapes]
        if c:
            return max(c, key=lambda r: r.case.elements)
    return None


def shapes(results, out: Path, figures: list) -> None:
    """Deformed shapes at a few instants: method C solid, method T dashed (finest mesh, lobatto)."""
    plt = _plt()
    panels = [("straight", H2) for H2 in sorted(_values(_select(results, problem="straight"), "H2"), reverse=True)]
    panels += [("folded", a) for a in _values(_select(results, problem="folded"), "angle")]
    if not panels:
        return
    ncol = min(3, len(panels))
    nrow = -(-len(panels) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.4 * ncol, 3.6 * nrow + 0.6), squeeze=False, layout="constrained")
    for ax in axes.ravel()[len(panels) :]:
        ax.set_visible(False)
    cmap = plt.get_cmap("viridis")
    gap = 0.0  # the largest distance between the shapes of the two methods
    for ax, (problem, par) in zip(axes.ravel(), panels):
        n = None
        kw = dict(problem=problem) | (dict(H2=par) if problem == "straight" else dict(angle=par))
        runs = {m: _representative(results, method=m, **kw) for m in ("constraint", "transformation")}
        if all(runs.values()):
            c, t = runs["constraint"], runs["transformation"]
            for time in set(c.shapes) & set(t.shapes):
                for a, b in zip(c.shapes[time], t.shapes[time]):
                    if a.shape == b.shape:
                        gap = max(gap, float(np.abs(a - b).max()))
        for m, style in (("constraint", "-"), ("transformation", "--")):
            r = runs[m]
            if r is None:
                continue
            times = sorted(r.shapes)
            for k, t in enumerate(times):
                color = cmap(k / max(1, len(times) - 1))
                for xy in r.shapes[t]:
                    ax.plot(
                        xy[:, 0],
                        xy[:, 1],
                        style,
                        color=color,
                        lw=1.0,
                        label=f"t = {t:g} s" if m == "constraint" and xy is r.shapes[t][0] else None,
                    )
            n = r.case.elements
        ax.plot([0], [0], "k^", ms=6)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_title(
            (f"stepped, H2 = {par * 1e3:g} mm" if problem == "straight" else f"folded, angle {par:+g}°")
            + (f", {n} el." if n else ""),
            fontsize=9,
        )
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncols=3, fontsize=6)  # below the panel
    _save(
        fig,
        out,
        "shapes.png",
        f"Deformed shapes at a few instants (finest mesh, Lobatto): method C solid, method T dashed, at most "
        f"{gap:.1e} m apart",
        figures,
    )


def histories(results, out: Path, figures: list) -> None:
    """Strain time histories at both sides of B, kinematic and force-balance, both methods."""
    plt = _plt()
    for problem in ("straight", "folded"):
        pr = _select(results, problem=problem)
        if not pr:
            continue
        pars = sorted(_values(pr, "H2"), reverse=True) if problem == "straight" else _values(pr, "angle")
        methods = [m for m in ("transformation", "constraint") if _select(pr, method=m)]
        meshes = _values(pr, "elements")
        n = 8 if 8 in meshes else meshes[0]
        integ = "lobatto" if _select(pr, integration="lobatto") else _values(pr, "integration")[0]
        fig, axes = plt.subplots(len(pars), len(methods), figsize=(5.2 * len(methods), 2.6 * len(pars)), squeeze=False)
        for i, par in enumerate(pars):
            for j, m in enumerate(methods):
                ax = axes[i, j]
                kw = dict(H2=par) if problem == "straight" else dict(angle=par)
                for r in _select(pr, method=m, elements=n, integration=integ, **kw):
                    h = r.history
                    if not h:
                        continue
                    ax.plot(h["t"], h["kinematic_left"], color="tab:blue", lw=1.0, label="left, kinematic")
                    ax.plot(h["t"], h["kinematic_right"], color="tab:red", lw=1.0, label="right, kinematic")
                    ax.plot(h["t"], h["force_left"], "--", color="tab:cyan", lw=1.0, label="left, force")
                    ax.plot(h["t"], h["force_right"], "--", color="tab:orange", lw=1.0, label="right, force")
                    ax.axvline(r.t, color="0.6", lw=0.6)
                name = f"H2 = {par * 1e3:g} mm" if problem == "straight" else f"angle {par:+g}°"
                ax.set_title(f"method {SHORT[m]}, {name}", fontsize=9)
                ax.grid(alpha=0.3)
                ax.set_ylabel("strain at B")
                if i == len(pars) - 1:
                    ax.set_xlabel("t [s]")
                ax.legend(fontsize=6)
        title = "Stepped beam" if problem == "straight" else "Folded beam"
        fig.suptitle(f"{title}: strain at both sides of B, {n} elements per member, {integ}", fontsize=10)
        fig.tight_layout()
        _save(
            fig,
            out,
            f"history_{problem}.png",
            f"{title}: strain histories at both sides of B, kinematic (solid) and force balance (dashed), "
            f"{n} elements per member, {integ} integration; grey line: the report instant",
            figures,
        )


def reference_ladders(references: dict, tolerance: float, out: Path, figures: list) -> None:
    """Force-balance joint strains of the reference runs against the step, relative to the reference,
    with the band of the references' convergence criterion (relative `tolerance`)."""
    if not references:
        return
    plt = _plt()

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
    for k, (key, ref) in enumerate(references.items()):
        lad = np.array([row[:3] for row in ref.ladder])
        name = f"straight H2={key[1]:g}" if key[0] == "straight" else f"folded {key[1]:+g}°"
        color = MESH_COLORS[k % len(MESH_COLORS)]
        axes[0].semilogx(lad[:, 0], lad[:, 1] / ref.strain_left - 1, "o-", color=color, ms=3, label=name)
        axes[1].semilogx(lad[:, 0], lad[:, 2] / ref.strain_right - 1, "o-", color=color, ms=3, label=name)
    for ax, side in zip(axes, ("left (AB at B)", "right (BC at B)")):
        ax.axhspan(-tolerance, tolerance, color="0.85", zorder=0, label=f"±{100 * tolerance:g} %")
        ax.set_yscale("symlog", linthresh=tolerance / 10)
        ax.set_xlabel("time step h [s]")
        ax.set_ylabel("relative difference from the reference")
        ax.set_title(f"method C, force balance, {side}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right center", fontsize=7)
    _save(
        fig,
        out,
        "reference_convergence.png",
        f"Convergence of the joint strains with the time step (reference runs), symmetric log scale; grey band: "
        f"the ±{100 * tolerance:g} % criterion of the references",
        figures,
    )


def make_figures(results, references: dict, reference_tolerance: float, out: Path) -> list[tuple[str, str]]:
    """Write every figure into out; return (file name, caption) pairs."""
    out = Path(out)
    figures: list = []
    straight_profiles(results, out, figures, zoom=False)
    straight_profiles(results, out, figures, zoom=True)
    folded_profiles(results, out, figures)
    shapes(results, out, figures)
    histories(results, out, figures)
    reference_ladders(references, reference_tolerance, out, figures)
    return figures
