"""1 and 2 MPI ranks give the same forces and layer sums; K_w written from numpy reaches
the forces on the next run, ghost atoms included."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
MPIRUN = Path(sys.executable).parent / "mpirun"


def run(ranks, tmp_path):
    out = tmp_path / f"np{ranks}.json"
    subprocess.run([str(MPIRUN), "-np", str(ranks), sys.executable, str(HERE / "mpi_script.py"), str(out)],
                   check=True, timeout=300, capture_output=True)
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mpi")
    return run(1, tmp), run(2, tmp)


def test_two_ranks_really_split_the_packing(results):
    assert [r["ranks"] for r in results] == [1, 2]
    assert 0 < results[1]["nlocal_rank0"] < 125
    assert results[1]["nghost_rank0"] > 0


def test_forces_equal_across_ranks(results):
    one, two = (np.array(r["forces"]) for r in results)
    assert np.allclose(one, two, rtol=1e-12, atol=1e-12 * np.abs(one).max())


def test_layer_sums_equal_across_ranks_and_match_numpy(results):
    one, two = (np.array(r["layer_sums"]) for r in results)
    assert np.allclose(one, two, rtol=1e-12)
    ref = np.array(results[0]["ref_layers"])
    assert np.allclose(one[:, :3], ref, rtol=1e-9)
    assert one[:, 3].sum() == 125


def test_kw_written_from_numpy_acts_on_ghost_pairs(results):
    """Under 2 ranks some contacts pair an owned atom with a ghost: the water force there
    needs the ghost's K_w, written on the other rank."""
    for r in results:
        water, ref = np.array(r["water_forces"]), np.array(r["ref_water_forces"])
        assert np.abs(ref).max() > 0
        assert np.allclose(water, ref, rtol=1e-8, atol=1e-8 * np.abs(ref).max())
