"""Every example model file runs through `ancf run`, and its results say what physics says."""

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from frame_theory import displacement

from ancf.cli import main
from ancf.io import read_model

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))


def run(path: Path, out: Path) -> dict:
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    return json.loads((out / "summary.json").read_text())


def sides(summary: dict, i: int) -> dict:
    """Joint sides at output instant i by (member, end)."""
    return {(d["member"], d["end"]): d for d in summary["outputs"][i]["joint_sides"]}


def test_there_are_examples():
    assert {p.name for p in EXAMPLES} >= {"stepped_beam.toml", "folded_beam.toml", "l_frame.toml"}


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_every_example_runs_and_reports_every_joint_side(path, tmp_path):
    model = read_model(path)
    summary = run(path, tmp_path / "out")
    kind = model.analysis.kind
    if kind == "dynamic":
        expected = list(model.analysis.output_times)
    else:  # the load factor of the state: 1 for an equilibrium, 0 for the reference state
        expected = [0.0] if kind == "modal" and model.analysis.about == "reference" else [1.0]
    assert [o["time"] for o in summary["outputs"]] == pytest.approx(expected, abs=1e-12)
    ends = [(model.structure.members[e.member].name, e.at_start) for j in model.system.cmap.joints for e in j.ends]
    for output in summary["outputs"]:
        reported = [(d["member"], d["end"] == "start") for d in output["joint_sides"]]
        assert reported == ends
        assert all(np.isfinite([d["strain"], d["force_strain"]]).all() for d in output["joint_sides"])
    with h5py.File(tmp_path / "out" / "results.h5") as f:
        assert f["time"].shape == (len(expected),) and np.all(np.isfinite(f["q"][:]))


def test_stepped_beam_method_c_strain_jumps_by_h1_over_h2(tmp_path):
    path = next(p for p in EXAMPLES if p.stem == "stepped_beam")
    model = read_model(path)
    assert model.system.cmap.joints[0].method == "constraint"
    H1, H2 = (model.structure.member(n).section for n in ("AB", "BC"))
    area_ratio = H1.A / H2.A  # = H1/H2 = 2 for equal widths
    summary = run(path, tmp_path / "out")
    for i in range(len(summary["outputs"])):
        s = sides(summary, i)
        left, right = s["AB", "end"], s["BC", "start"]
        assert right["force_strain"] / left["force_strain"] == pytest.approx(area_ratio, rel=0.01)
        assert right["strain"] / left["strain"] == pytest.approx(area_ratio, rel=0.02)


def test_folded_beam_method_c_gives_different_strains_on_the_two_sides(tmp_path):
    path = next(p for p in EXAMPLES if p.stem == "folded_beam")
    summary = run(path, tmp_path / "out")
    assert main(["plot", str(tmp_path / "out" / "results.h5"), "--out", str(tmp_path / "figs")]) == 0
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["energy.png", "shape.png", "strain.png"]
    for i in range(len(summary["outputs"])):
        s = sides(summary, i)
        left, right = s["AB", "end"], s["BC", "start"]
        assert abs(left["strain"] - right["strain"]) > 0.2 * max(abs(left["strain"]), abs(right["strain"]))
        for side in (left, right):  # method C: the slope length and the force balance agree
            assert side["strain"] == pytest.approx(side["force_strain"], rel=0.02)


def test_l_frame_tip_displacement_is_that_of_linear_frame_theory(tmp_path):
    path = next(p for p in EXAMPLES if p.stem == "l_frame")
    structure = read_model(path).structure
    theory = [dict(start=m.start, end=m.end, EA=m.EA, EI=m.EI) for m in structure.members]
    loads = [(load.point, load.force) for load in structure.point_loads]
    tip = structure.point_loads[0].point
    run(path, tmp_path / "out")
    with h5py.File(tmp_path / "out" / "results.h5") as f:
        u = f["members/beam/position"][0, -1] - f["members/beam/reference_position"][-1]
    exact = np.array([displacement(theory, loads, tip, d) for d in ((1, 0), (0, 1))])
    assert np.abs(exact).min() > 0.05 * np.abs(exact).max()  # both components matter
    assert np.abs(u - exact).max() < 2e-3 * np.abs(exact).max()


def test_stepped_beam_strain_output_is_where_the_element_sees_it(tmp_path):
    """results.h5 gives the axial strain at the element ends and midpoints (the Lobatto rule's
    points), where it is the strain the element's energy sees. In between, the cubic's interpolated
    strain is polluted by bending (member BC at 2.5 s: up to 20 times the largest sampled value):
    the output must not carry those points."""
    import ancf

    path = next(p for p in EXAMPLES if p.stem == "stepped_beam")
    model = read_model(path)
    run(path, tmp_path / "out")
    with h5py.File(tmp_path / "out" / "results.h5") as f:
        g = f["members/BC"]
        member = model.structure.member("BC")
        element = member.length / member.elements
        assert np.allclose(g["s"][:], np.arange(2 * member.elements + 1) * element / 2)  # ends and midpoints
        sampled = np.abs(g["strain"][-1]).max()
        q = f["q"][-1]
    between = ancf.along_member(model.system, q, "BC", points_per_element=16)
    assert np.abs(between.strain).max() > 10 * sampled  # the pollution the output leaves out


def portal_frequencies(method: str, elements: int, tmp_path: Path) -> np.ndarray:
    """The example's six lowest frequencies with another joint method or mesh (from its text)."""
    path = next(p for p in EXAMPLES if p.stem == "portal_modes")
    text = path.read_text().replace('joint_method = "constraint"', f'joint_method = "{method}"')
    variant = tmp_path / f"portal_{method}_{elements}.toml"
    variant.write_text(text.replace("elements = 8", f"elements = {elements}"))
    summary = run(variant, tmp_path / variant.stem)
    return np.array([m["frequency_hz"] for m in summary["modes"]])


def test_portal_frame_modes_agree_with_method_t_and_converge(tmp_path):
    path = next(p for p in EXAMPLES if p.stem == "portal_modes")
    summary = run(path, tmp_path / "out")
    frequencies = np.array([m["frequency_hz"] for m in summary["modes"]])
    assert [m["mode"] for m in summary["modes"]] == [1, 2, 3, 4, 5, 6]
    with h5py.File(tmp_path / "out" / "results.h5") as f:
        np.testing.assert_array_equal(f["modes/frequency"][:], frequencies)
        assert f.attrs["analysis"] == "modal" and f["modes"].attrs["about"] == "reference"
        u = np.concatenate([f[f"members/{m}/shape/mode_displacement"][:] for m in f["members"]], axis=1)
        np.testing.assert_allclose(np.linalg.norm(u, axis=-1).max(axis=1), 1.0, rtol=1e-12)
    assert len(list((tmp_path / "out" / "vtk").glob("modes_*.vtp"))) == 6
    converged = portal_frequencies("constraint", 32, tmp_path)
    method_t = portal_frequencies("transformation", 8, tmp_path)
    method_t_fine = portal_frequencies("transformation", 32, tmp_path)
    # 8 elements per member are within 0.1 % of 32, with either method
    assert np.abs(frequencies / converged - 1).max() < 1e-3
    assert np.abs(method_t / converged - 1).max() < 1e-3
    # method T ties the slope lengths at the joints: it is stiffer, and converges from above
    assert np.all(method_t >= frequencies * (1 - 1e-9))
    assert np.all(np.abs(method_t_fine - converged) <= np.abs(method_t - converged))


def test_spin_up_drive_applies_the_hub_torque_and_the_centrifugal_pull(tmp_path):
    """The drive's moment during the spin-up is nearly that of the rigid beam, I theta'' with
    I = rho A L^3 / 3; after it the drive pulls the beam in by N(0) = rho A omega^2 L^2 / 2 and has
    done the work of the kinetic energy I omega^2 / 2 (the strain energy is 1e-4 of it)."""
    path = next(p for p in EXAMPLES if p.stem == "spin_up")
    model = read_model(path)
    beam, drive = model.structure.members[0], model.structure.drives[0]
    omega, duration = drive.angle.parameters
    inertia = beam.rho_A * beam.length**3 / 3
    outputs = run(path, tmp_path / "out")["outputs"]
    assert main(["plot", str(tmp_path / "out" / "results.h5"), "--out", str(tmp_path / "figs")]) == 0
    assert "loads.png" in [p.name for p in (tmp_path / "figs").iterdir()]  # the drive's reactions against time
    with h5py.File(tmp_path / "out" / "results.h5") as f:
        assert f["drives/moment"].shape == (len(outputs), 1) and f["drives/force"].shape == (len(outputs), 1, 2)
    times = [o["time"] for o in outputs]
    middle = outputs[times.index(pytest.approx(duration / 2))]
    assert middle["drives"][0]["moment"] == pytest.approx(inertia * drive.angle(duration / 2)[2], rel=0.02)
    last = outputs[-1]
    pull = np.hypot(*last["drives"][0]["force"])
    assert pull == pytest.approx(beam.rho_A * omega**2 * beam.length**2 / 2, rel=0.01)
    assert last["energy"]["work"] == pytest.approx(inertia * omega**2 / 2, rel=0.01)


def test_tripod_top_sags_as_the_truss_of_its_legs(tmp_path):
    """Without gravity, the top of the tripod (legs of length L at angle alpha from the vertical,
    pinned feet, rigid top) sinks by P L / (3 EA cos^2 alpha) under a vertical load P, as a truss:
    the rigid top adds bending of order (h / L)^2. With gravity (the example) it sinks a little more."""
    import ancf

    path = next(p for p in EXAMPLES if p.stem == "tripod")
    model = read_model(path)
    structure = model.structure
    top = np.array(structure.point_loads[0].point)
    P = -structure.point_loads[0].force[2]
    leg = structure.members[0]
    cos_alpha = top[2] / leg.length
    truss = P * leg.length / (3 * leg.EA * cos_alpha**2)
    structure.gravity = (0.0, 0.0, 0.0)
    system = ancf.System(structure)
    sag = top[2] - ancf.point_position(system, ancf.solve_static(system).q, tuple(top))[2]
    assert sag == pytest.approx(truss, rel=1e-3)
    run(path, tmp_path / "out")
    with h5py.File(tmp_path / "out" / "results.h5") as f:
        assert truss < top[2] - f["members/leg_a/position"][0, -1, 2] < 1.2 * truss


def test_pendulum_in_space_starts_with_its_kinetic_energy_and_keeps_it_to_second_order():
    """The turning pendulum: E(0) = rho A omega^2 L^3 / 6, and generalized-alpha's energy error
    shrinks four times with half the step (second order)."""
    from dataclasses import replace

    model = read_model(next(p for p in EXAMPLES if p.stem == "pendulum_3d"))
    member, omega = model.structure.members[0], model.analysis.angular_velocity[2]
    drift = []
    for step in (model.analysis.step, model.analysis.step / 2):
        energy = replace(model.analysis, step=step).solve(model.system).total_energy
        assert energy[0] == pytest.approx(member.rho_A * omega**2 * member.length**3 / 6, rel=1e-12)
        drift.append(np.abs(energy - energy[0]).max() / energy[0])
    assert 3.5 < drift[0] / drift[1] < 4.5
