"""The shipped policy (examples/policies/pollination4_velocity_ppo.zip, trained by
examples/train_vec_ppo.py; docs/env.md "A policy that learns") loads with the settings of its
policy.json, fits the scenario's spaces, and pollinates where uniform random actions do not.
The 10-seed full-fidelity evaluation against the allocator is benchmarks/eval_policy.py (minutes).
The wrench-mode hover policy (examples/policies/hover_wrench_ppo.zip) hovers where the uncontrolled
vehicle crashes (its 10-seed evaluation: benchmarks/eval_hover.py, seconds)."""
import json
import sys
from pathlib import Path

import pytest

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

REPO = Path(__file__).resolve().parents[1]
POLICY = REPO / "examples" / "policies" / "pollination4_velocity_ppo.zip"


def _eval_module():
    sys.path.insert(0, str(REPO / "benchmarks"))
    try:
        import eval_policy
    finally:
        sys.path.pop(0)
    return eval_policy


@pytest.mark.slow
def test_shipped_policy_pollinates_where_random_does_not():
    from stable_baselines3 import PPO

    from fwmav_swarm.envs.pollination import PollinationEnv
    meta = json.loads(POLICY.with_suffix(".json").read_text())
    assert meta["scenario"] == "pollination" and meta["overrides"]["control.action_mode"] == "velocity"
    model = PPO.load(str(POLICY), device="cpu")
    probe = PollinationEnv(meta["scenario"], overrides=meta["overrides"])
    assert model.observation_space.shape == probe.observation_space(probe.possible_agents[0]).shape
    assert model.action_space.shape == probe.action_space(probe.possible_agents[0]).shape
    ep = _eval_module()
    seeds, cycles = [10000, 10001], 690                  # 30 s at averaged fidelity: seconds of wall time
    trained, minutes, ended = ep.run_env(meta["scenario"], meta["overrides"], seeds, cycles, "averaged",
                                         lambda o: model.predict(o, deterministic=True)[0])
    rand, _, _ = ep.run_env(meta["scenario"], meta["overrides"], seeds, cycles, "averaged", None)
    assert set(ended) == {"burnt_out", "crashed"} and ended["burnt_out"] == 0   # nobody burns out in 30 s
    assert minutes == pytest.approx(2 * cycles * probe.scenario.control_dt / 60.0, rel=1e-12)   # the whole window
    assert trained >= 3 and rand == 0, (trained, rand)


HOVER_POLICY = REPO / "examples" / "policies" / "hover_wrench_ppo.zip"


def test_shipped_wrench_policy_hovers_where_the_uncontrolled_vehicle_crashes():
    """The issue-15 stretch policy (wrench mode: no attitude loop, open-loop unstable) holds the
    hover of benchmarks/eval_hover.py's definition for 10 s at full fidelity, where the zero action
    (F_z = weight, no torque) tips over and crashes (the 10-seed evaluation is the benchmark)."""
    from stable_baselines3 import PPO
    sys.path.insert(0, str(REPO / "benchmarks"))
    try:
        import eval_hover
    finally:
        sys.path.pop(0)
    meta = json.loads(HOVER_POLICY.with_suffix(".json").read_text())
    ov = {k: v for k, v in meta["overrides"].items() if k not in eval_hover.TRAINING_ONLY}
    assert ov["control.action_mode"] == "wrench" and meta["scenario"] == "hover"
    model = PPO.load(str(HOVER_POLICY), device="cpu")
    seeds = [10000, 10001]
    pol = eval_hover.run(meta["scenario"], ov, "full", lambda o: model.predict(o, deterministic=True)[0], seeds=seeds)
    zero = eval_hover.run(meta["scenario"], ov, "full", kind="zero", seeds=seeds)
    assert pol["n_hovered"] == 2 and all(z >= 0.5 for z in pol["min_height_m"]), pol
    assert zero["n_hovered"] == 0 and all(s == "crashed" for s in zero["end_status"]), zero


def test_the_allocator_baseline_flies_the_vehicles_its_calibration_is_for():
    """eval_policy's allocator flies the scenario's vehicles on every episode seed, as the env does and
    as the calibration was made for (it once drew new vehicles per seed and flew them on another
    vehicle set's calibration: on these seeds a vehicle crashed 1.2-1.7 s after take-off)."""
    from fwmav_swarm.envs.pollination import PollinationEnv
    ep = _eval_module()
    meta = json.loads(POLICY.with_suffix(".json").read_text())
    probe = PollinationEnv(meta["scenario"], overrides=meta["overrides"])
    flowers, minutes, ended = ep.run_allocator(meta["scenario"], meta["overrides"], [10001, 10002, 10003], 46, "full",
                                               probe.calibration)
    assert ended == {"burnt_out": 0, "crashed": 0}, ended
    other = PollinationEnv(meta["scenario"], overrides={**meta["overrides"], "simulation.seed": 5}).calibration
    with pytest.raises(ValueError, match="variation seed"):
        ep.run_allocator(meta["scenario"], meta["overrides"], [10001], 2, "full", other)
