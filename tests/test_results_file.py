"""ancf.save: a solution from Python in results.h5's layout, read back as the API gives it; an
existing file is replaced only by a complete one."""

import h5py
import numpy as np
import pytest

import ancf
from ancf.io import results as results_module

E, RHO = 2.0e11, 7800.0


def l_frame(method):
    s = ancf.Structure(joint_method=method)
    s.add_member("column", (0, 0), (0, 1), elements=4, width=0.02, height=0.02, E=E, density=RHO)
    s.add_member("beam", (0, 1), (1, 1), elements=4, width=0.02, height=0.01, E=E, density=RHO)
    s.add_support((0, 0), "clamped")
    s.add_point_load((1, 1), (200.0, -500.0))
    return ancf.System(s)


@pytest.mark.parametrize("method", ["transformation", "constraint"])
def test_saved_static_solution_reads_back_as_the_api_gives_it(tmp_path, method):
    system = l_frame(method)
    sol = ancf.solve_static(system, load_steps=2)
    path = ancf.save(sol, tmp_path / "frame.h5")
    sides = ancf.joint_sides(system, sol.q)
    with h5py.File(path) as f:
        assert f.attrs["analysis"] == "static" and f.attrs["joint_method"] == method
        np.testing.assert_array_equal(f["q"][0], sol.q)
        np.testing.assert_array_equal(f["joint_sides/force_strain"][0], [d.force_strain for d in sides])
        np.testing.assert_array_equal(f["joint_sides/strain"][0], [d.strain for d in sides])
        assert list(f["joint_sides"].attrs["member"]) == [d.member for d in sides]
        for name in ("column", "beam"):
            s = f[f"members/{name}/s"][()]
            values = ancf.member_values(system, sol.q, name, s)
            np.testing.assert_allclose(f[f"members/{name}/strain"][0], values.strain, rtol=0, atol=1e-15)
            np.testing.assert_allclose(f[f"members/{name}/position"][0], values.position, rtol=0, atol=1e-15)
            assert f[f"members/{name}/strain"].attrs["units"] == "1"
        assert f["energy/strain"].attrs["units"] == "J" and f["time"].attrs["units"] == "s"
        # the joint's force balance: the two sides' forces on the joint cancel (no load there)
        force = f["joint_sides/force"][0]
        assert np.abs(force.sum(axis=0)).max() < 1e-6 * np.abs(force).max()
    assert [p.name for p in tmp_path.iterdir()] == ["frame.h5"]


def test_saved_trajectory_has_every_output_instant(tmp_path):
    system = l_frame("constraint")
    traj = ancf.solve_dynamic(system, t_end=0.004, step=0.001)
    path = ancf.save(traj, tmp_path / "run.h5")
    with h5py.File(path) as f:
        np.testing.assert_array_equal(f["time"][()], traj.t)
        np.testing.assert_array_equal(f["q"][()], traj.q)
        np.testing.assert_array_equal(f["lam"][()], traj.lam)
        assert f["joint_sides/force_strain"].shape == (len(traj.t), 2)
        last = ancf.joint_sides(system, traj.q[-1], traj.a[-1])
        np.testing.assert_array_equal(f["joint_sides/force_strain"][-1], [d.force_strain for d in last])


def test_an_existing_file_is_replaced_only_by_a_complete_one(tmp_path, monkeypatch):
    system = l_frame("transformation")
    sol = ancf.solve_static(system, load_steps=1)
    path = tmp_path / "frame.h5"
    path.write_bytes(b"an earlier result")

    def fail_halfway(results, model, target):
        target.write_bytes(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(results_module, "write_hdf5", fail_halfway)
    with pytest.raises(OSError, match="disk full"):
        ancf.save(sol, path)
    assert path.read_bytes() == b"an earlier result"
    assert [p.name for p in tmp_path.iterdir()] == ["frame.h5"]
    with pytest.raises(TypeError, match="Trajectory, a StaticSolution or Results"):
        ancf.save(sol.q, path)
    assert path.read_bytes() == b"an earlier result"
