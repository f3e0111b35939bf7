"""Gating a renderer from pytest through sbv's Python module.

    SBV_SCENE=scene.gltf SBV_CANDIDATE=frame.exr python3 -m pytest docs/ci/test_renderer_accuracy.py

(PYTHONPATH holding the sbv module, e.g. build/python.) Each test reads
one check of the candidate against the exact reference."""
import os

import pytest
import sbv


@pytest.fixture(scope="module")
def result():
    scene = sbv.load(os.environ["SBV_SCENE"])
    return sbv.check(scene, os.environ["SBV_CANDIDATE"])  # sbv check's default gates


def test_default_gates_hold(result):
    failed = [g for g in result["gates"] if g["status"] == "failed"]
    assert not failed, "; ".join(f"{g['metric']} = {g.get('value')} beyond {g['bound']} ({g['reason']})" for g in failed)


def test_alpha_error_within_budget(result):
    alpha = result["results"]["candidate"]["frames"][0]["pixel"]["alpha"]
    assert alpha["rmse"] <= 0.02, f"alpha RMSE {alpha['rmse']:.4g} (worst pixel {alpha['max_pixel']})"
