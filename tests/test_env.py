"""The environment seam the trainer stands on: true final observations, gymnasium 1.x's vector
info layout, refused actions, and the thread policy."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from fluidrl.app import make_env, make_scene

FAST = ["solver.threads=1", "solver.nx=40", "solver.ny=24", "scene.steps=6"]


def test_final_obs_is_the_last_observation_of_the_ended_episode() -> None:
    env = make_env("balance_smoke_ball", FAST, num_envs=2)
    env.reset(seed=[5, 6])
    twin = copy.deepcopy(env.scene)       # an un-reset copy of the scene, stepped alongside
    act = np.tile([0.3, -0.2, 1.0], (2, 1))
    for _ in range(6):
        obs, _, term, trunc, info = env.step(act)
        twin.step(act[:, None, :])
    assert trunc.all() and info["_final_obs"].all()
    want = twin.observe(0)
    for b in range(2):
        for k in ("field", "features"):
            np.testing.assert_array_equal(info["final_obs"][b][k], want[k][b])
    # and the returned observation is the new episode's, which differs
    assert not np.array_equal(obs["features"][0], want["features"][0])


def test_infos_have_the_gymnasium_vector_layout() -> None:
    env = make_env("balance_smoke_ball", FAST, num_envs=3)
    env.reset(seed=[0, 1, 2])
    env.scene.reset([1], [1])
    for _ in range(3):
        env.step(np.zeros((3, 3)))
    env.scene.step_index[1] = 0            # member 1 ends three steps after the others
    for _ in range(3):
        _, _, _, trunc, info = env.step(np.zeros((3, 3)))
    assert trunc.tolist() == [True, False, True]
    assert info["_final_obs"].tolist() == [True, False, True] and info["final_obs"][1] is None
    fi = info["final_info"]
    assert fi["_episode_metrics"].tolist() == [True, False, True]
    assert fi["episode_metrics"]["distance"].shape == (3,) and fi["episode_metrics"]["_distance"].tolist() == [True, False, True]
    assert info["reward_position"].shape == (3,) and info["_reward_position"].all()


def test_without_autoreset_an_ended_member_holds_still_until_reset() -> None:
    """The evaluation protocol's mode: member 1 ends three steps after member 0, which meanwhile
    steps idle (jets off whatever the action) and reports its end once."""
    from fluidrl.scenes.env import FluidVectorEnv

    env = FluidVectorEnv(make_scene("balance_smoke_ball", FAST, batch=2), autoreset=False)
    assert env.metadata["autoreset_mode"].name == "DISABLED"
    env.reset(seed=[0, 1])
    env.scene.step_index[1] = -3
    on = np.tile([0.0, 0.0, 1.0], (2, 1))
    ends = []
    for _ in range(9):
        obs, _, _, _, info = env.step(on)
        ends.append(info.get("_final_info", np.zeros(2, dtype=bool)).tolist())
        assert env.last_result is not None and env.last_result.terms["position"].shape == (2, 1)
    assert ends[5] == [True, False] and ends[8] == [False, True] and sum(map(sum, ends)) == 2
    assert env.scene.jet_on.tolist() == [[0.0], [1.0]]          # member 0 ended: idle
    assert env.scene.step_index.tolist() == [9, 6]              # not restarted
    np.testing.assert_array_equal(obs["features"], env.scene.observe(0)["features"])
    _, _, _, _, info = env.step(on)
    assert env.scene.jet_on.tolist() == [[0.0], [0.0]] and "_final_info" not in info
    env.reset(seed=[0, 1])
    env.step(on)
    assert env.scene.jet_on.tolist() == [[1.0], [1.0]]          # a reset starts them again


def test_non_finite_action_is_refused_naming_it() -> None:
    env = make_env("balance_smoke_ball", FAST)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite.*nan"):
        env.step(np.array([0.0, np.nan, 1.0]))
    venv = make_env("balance_smoke_ball", FAST, num_envs=2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"finite.*inf.*\(1, 2\)"):
        venv.step(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, np.inf]]))
    assert np.isfinite(venv.scene.jet_state).all()       # nothing stepped


@pytest.mark.parametrize("action", [np.zeros(2), np.zeros((1, 3)), "left", [[1, 2], [3]]])
def test_wrong_action_shape_or_type_names_the_expected_shape(action) -> None:
    env = make_env("balance_smoke_ball", FAST)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(3,\)"):
        env.step(action)


def test_stepping_a_finished_episode_raises() -> None:
    env = make_env("balance_smoke_ball", FAST)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))
    env.reset(seed=0)
    for _ in range(6):
        *_, trunc, _ = env.step(np.zeros(3))
    assert trunc
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))
    env.reset(seed=1)
    env.step(np.zeros(3))


def test_unseeded_members_do_not_replay_evaluation_episodes() -> None:
    sc = make_scene("balance_smoke_ball", FAST, batch=2)
    sc.reset()                                  # no seeds: each member's own generator
    unseeded = sc.sim.body_state[:, :2].copy()
    sc.reset(seeds=[0, 1])                      # evaluation episodes 0 and 1
    assert not np.allclose(unseeded, sc.sim.body_state[:, :2])


def test_thread_policy_sets_numba_and_torch() -> None:
    import numba
    import torch

    from fluidrl.runtime import ThreadPolicy, set_threads

    before = (numba.get_num_threads(), torch.get_num_threads())
    try:
        used = set_threads(ThreadPolicy(numba_threads=1, torch_threads=1))
        assert used == ThreadPolicy(1, 1) and numba.get_num_threads() == 1 and torch.get_num_threads() == 1
    finally:
        numba.set_num_threads(before[0])
        torch.set_num_threads(before[1])
