"""The compiled kernels stay inside their arrays: one run of each solver with Numba's bounds checks on."""

import os
import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent(
    """
    import numpy as np
    import ancf
    from ancf.studies.benchmarks import folded_beam, stepped_beam

    for method in ("transformation", "constraint"):
        system = ancf.System(stepped_beam(method, 0.002, 4))
        tr = ancf.solve_dynamic(system, 0.05, 0.01)
        assert np.all(np.isfinite(tr.total_energy))
        system = ancf.System(folded_beam(method, 2), "gauss")
        tr = ancf.solve_dynamic(system, 0.03, 0.01, linear_solver="sparse")
        assert np.all(np.isfinite(tr.q))
        s = stepped_beam(method, 0.002, 3)
        s.supports.clear()
        s.add_support((0.0, 0.0), "clamped")
        sol = ancf.solve_static(ancf.System(s))
        ancf.joint_sides(sol.system, sol.q)
    print("ok")
    """
)


@pytest.mark.memory
def test_kernels_run_with_bounds_checks(tmp_path):
    env = dict(os.environ, NUMBA_BOUNDSCHECK="1", NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    result = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip() == "ok"
