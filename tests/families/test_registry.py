"""A family registered through the `meco.families` entry point group is a family like the built-in ones: in
the registry, in the manifest the service reads, and through `meco sim check`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sim.families import ALL, BUILT_IN, FamilyRegistrationError, load, refresh
from tests.families.conftest import REPO, write_distribution
from tests.families.toy import Toy

MECO = Path(sys.executable).with_name("meco")


def test_an_entry_point_family_is_registered_beside_the_built_in_ones(toy_dist: Path) -> None:
    assert "toy" not in ALL
    sys.path.insert(0, str(toy_dist))
    refresh()
    try:
        assert set(ALL) == set(BUILT_IN) | {"toy"}
        assert ALL["toy"] is Toy and isinstance(load("toy"), Toy)
    finally:
        sys.path.remove(str(toy_dist))
        refresh()
    assert "toy" not in ALL
    with pytest.raises(KeyError, match="valid: " + ", ".join(sorted(BUILT_IN))):
        load("toy")


def test_an_entry_point_that_names_no_family_is_refused(tmp_path: Path) -> None:
    root = write_distribution(tmp_path, "meco-broken-family", {"toy": "tests.families.toy:BLOCK"})
    sys.path.insert(0, str(root))
    refresh()
    try:
        with pytest.raises(FamilyRegistrationError, match="toy = tests.families.toy:BLOCK .* not a Family"):
            list(ALL)
    finally:
        sys.path.remove(str(root))
        refresh()


def test_the_manifest_lists_entry_point_families(toy_env: dict[str, str]) -> None:
    out = subprocess.run([sys.executable, "-m", "sim.families.manifest"], capture_output=True, text=True,
                         env=toy_env, cwd=REPO, timeout=300, check=True)
    facts = json.loads(out.stdout)
    assert set(facts) == set(BUILT_IN) | {"toy"}
    assert facts["toy"]["objects"] == ["block_a", "block_b"]  # the welded cap and the hinged lid are no task's
    assert facts["toy"]["agents"] == ["Alice", "Bob"] and facts["toy"]["obstacle_names"] == ["post"]


def test_meco_sim_check_runs_the_toy_family_from_its_entry_point(toy_env: dict[str, str]) -> None:
    out = subprocess.run([str(MECO), "sim", "check", "--family", "toy", "--seeds", "0-3", "--workers", "1", "--json"],
                         capture_output=True, text=True, env=toy_env, cwd=REPO, timeout=600, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    report = json.loads(out.stdout)
    assert report["family"] == "toy" and [r["seed"] for r in report["results"]] == [0, 1, 2, 3]
    assert report["success_rate"] == 1.0, report
    assert all(r["steps"] == 2 for r in report["results"])
