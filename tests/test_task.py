"""Task model: visits, dwell, speed threshold, cross-pollination, capacity, collisions, impacts,
burn-out, hive landing, rewards; flower-field generation, placement and the wind model."""
import time

import numpy as np
import pytest

from fwmav_swarm import EVENT_BITS
from fwmav_swarm.pollination.scenario import Reward, Task, load_scenario
from fwmav_swarm.pollination.task import FlowerField, Status, TaskModel, generate_flowers, initial_positions
from fwmav_swarm.pollination.wind import WindField

DT = 0.05
HOVER = 0.2  # Task().hover_height_m


def model(flowers, n=1, hives=((0.0, 0.0),), hive_r=0.5, **task_kw):
    return TaskModel(flowers=flowers, hives_xy=np.asarray(hives, float), hives_radius=hive_r, n_vehicles=n,
                     cfg=Task(**task_kw), collision_radius_m=0.105, impact_speed_mps=1.0, burnout_case_c=80.0,
                     rest_height_m=0.1525)


def three_flowers(**kw):
    # A, B of species 0, C of species 1, 1 m apart, 0.5 m tall, dwell 1 s
    return FlowerField.from_arrays([[2, 0, 0.5], [3, 0, 0.5], [4, 0, 0.5]], [0, 0, 1], ("rose", "tulip"),
                                   radius=0.15, dwell=1.0, **kw)


def above(f, j, n=1, dz=HOVER):
    return np.tile(f.pos[j] + [0, 0, dz], (n, 1))


class Runner:
    """Feeds a TaskModel one vehicle state at a time."""

    def __init__(self, tm):
        self.tm = tm
        self.n = tm.n_vehicles

    def hold(self, pos, seconds, vel=None, T=30.0, ev=0, p=None):
        res = []
        for _ in range(int(round(seconds / DT))):
            v = np.zeros((self.n, 3)) if vel is None else np.broadcast_to(vel, (self.n, 3))
            res.append(self.tm.step(np.broadcast_to(pos, (self.n, 3)), v, np.full((self.n, 2), T),
                                    np.full(self.n, ev), DT, p))
        return res


def test_dwell_time_needed_before_a_visit_counts():
    f = three_flowers()
    tm = model(f)
    r = Runner(tm)
    r.hold(above(f, 0), 0.95)
    assert tm.visits[0] == 0 and tm.flower_visits[0] == 0 and tm.load.sum() == 0
    res = r.hold(above(f, 0), 0.05)
    assert tm.visits[0] == 1 and tm.flower_visits[0] == 1 and res[-1].visits[0] == 0
    assert tm.load[0, 0] == 1.0 and tm.flower_pollen[0] == 2.0     # picked up A's pollen
    # staying longer: no second visit until it leaves
    r.hold(above(f, 0), 3.0)
    assert tm.visits[0] == 1
    r.hold(above(f, 0) + [0.5, 0, 0], 0.1)
    r.hold(above(f, 0), 1.0)
    assert tm.visits[0] == 2


def test_speed_threshold_and_zone():
    f = three_flowers()
    tm = model(f, visit_speed_max_mps=0.15)
    r = Runner(tm)
    r.hold(above(f, 0), 3.0, vel=[0.2, 0, 0])                      # too fast the whole time
    assert tm.visits[0] == 0
    r.hold(above(f, 0), 0.6)                                        # slow for 0.6 s ...
    r.hold(above(f, 0), 0.05, vel=[0.3, 0, 0])                      # ... a fast moment resets the timer
    r.hold(above(f, 0), 0.6)
    assert tm.visits[0] == 0
    r.hold(above(f, 0), 0.4)
    assert tm.visits[0] == 1
    tm2 = model(f)
    r2 = Runner(tm2)
    r2.hold(above(f, 0, dz=HOVER + 0.2), 2.0)                       # above the vertical tolerance
    r2.hold(above(f, 0) + [0.16, 0, 0], 2.0)                       # outside the radius
    assert tm2.visits[0] == 0
    r2.hold(above(f, 0) + [0.1, 0.1, 0.1], 1.0)                    # inside the zone, off-centre
    assert tm2.visits[0] == 1


def test_cross_pollination_same_species_other_flower_only():
    f = three_flowers()
    tm = model(f)
    r = Runner(tm)
    r.hold(above(f, 0), 1.0)                                        # pick up at A (rose)
    r.hold(above(f, 0) + [0, 0.5, 0], 0.1)
    r.hold(above(f, 0), 1.0)                                        # A again: own pollen does not count
    assert not tm.flower_pollinated[0] and tm.flower_received[0] == 0
    assert tm.load[0, 0] == 2.0
    res = r.hold(above(f, 2), 1.0)                                  # C (tulip): wrong species
    assert not tm.flower_pollinated[2] and tm.flower_received[2] == 0
    assert tm.load[0, 0] == 2.0 and tm.load[0, 1] == 1.0             # picked up tulip pollen
    res = r.hold(above(f, 1), 1.0)                                  # B (rose): pollinated by A's pollen
    assert tm.flower_pollinated[1] and tm.flower_received[1] == 1.0
    assert tm.pollinations[0] == 1
    assert res[-1].terms["pollination"][0] == 1.0 and list(res[-1].pollinated) == [1]
    assert tm.load[0, 0] == 2.0                                     # delivered 1, picked up 1 of B
    assert tm.flower_pollinated.sum() == 1


def test_mixed_load_counts_as_foreign_everywhere():
    f = three_flowers()
    tm = model(f)
    r = Runner(tm)
    r.hold(above(f, 0), 1.0)                                        # 2 units of pollen from A
    r.hold(above(f, 0) + [0, 0.5, 0], 0.1)
    r.hold(above(f, 0), 1.0)
    assert tm.load[0, 0] == 2.0 and not tm.load_mixed[0, 0] and tm.load_source[0, 0] == 0
    r.hold(above(f, 1), 1.0)                                        # B pollinated, now carries A + B
    assert tm.load_mixed[0, 0] and tm.load[0, 0] == 2.0
    r.hold(above(f, 1) + [0, 0.5, 0], 0.1)
    r.hold(above(f, 0), 1.0)                                        # back at A: B's pollen pollinates A
    assert tm.flower_pollinated[0]


def test_capacities_vehicle_and_flower():
    f = FlowerField.from_arrays([[x, 0, 0.5] for x in (2, 3, 4, 5)], 0, ("rose",), dwell=0.5, capacity=[1, 5, 5, 5])
    tm = model(f, vehicle_pollen_capacity=2.0, pickup_units=1.5, deliver_units=0.5)
    r = Runner(tm)
    for j in range(4):
        r.hold(above(f, j), 0.5)
        assert tm.load[0].sum() <= 2.0 + 1e-12
    assert tm.flower_pollen[0] == 0.0                               # gave its only unit
    assert np.isclose(tm.load[0].sum(), 2.0)
    # two vehicles finishing at the same flower in the same step share its last unit
    f2 = FlowerField.from_arrays([[2, 0, 0.5]], 0, ("rose",), dwell=0.5, capacity=1.0)
    tm2 = model(f2, n=2)
    r2 = Runner(tm2)
    r2.hold(above(f2, 0, n=2), 0.5)
    assert tm2.visits.tolist() == [1, 1]
    assert np.isclose(tm2.load.sum(), 1.0) and tm2.flower_pollen[0] == 0.0


def test_collisions_counted_once_per_contact():
    f = three_flowers()
    tm = model(f, n=3)
    pos = np.array([[5, 5, 1], [5.2, 5, 1], [7, 5, 1]], float)       # 0.2 m < 2 x 0.105 m
    zeros = np.zeros((3, 3))
    T = np.full((3, 2), 30.0)
    ev = np.zeros(3, int)
    res = tm.step(pos, zeros, T, ev, DT)
    assert tm.collisions.tolist() == [1, 1, 0] and tm.collisions_total == 1
    assert res.terms["collision"].tolist() == [1, 1, 0] and res.reward[0] < 0
    tm.step(pos, zeros, T, ev, DT)                                  # still touching: not a new one
    assert tm.collisions_total == 1
    pos2 = pos.copy()
    pos2[1, 0] = 5.25                                               # apart (0.25 m)
    tm.step(pos2, zeros, T, ev, DT)
    tm.step(pos, zeros, T, ev, DT)                                  # touch again
    assert tm.collisions_total == 2 and tm.status.tolist() == [0, 0, 0]
    tm3 = model(f, n=3, collision_ends_vehicle=True)
    res = tm3.step(pos, zeros, T, ev, DT)
    assert tm3.status.tolist() == [Status.CRASHED, Status.CRASHED, Status.AIRBORNE]
    assert res.terminated.tolist() == [True, True, False]


def test_ground_impact_and_engine_events_end_vehicles():
    f = three_flowers()
    tm = model(f, n=4)
    pos = np.array([[5, 5, 0.16], [6, 5, 0.16], [7, 5, 1], [8, 5, 1]], float)
    vel = np.array([[0, 0, -1.5], [0, 0, -0.5], [0, 0, 0], [0, 0, 0]], float)
    ev = np.array([0, 0, EVENT_BITS["crashed"], EVENT_BITS["diverged"]])
    res = tm.step(pos, vel, np.full((4, 2), 30.0), ev, DT)
    assert tm.status.tolist() == [Status.CRASHED, Status.AIRBORNE, Status.CRASHED, Status.DIVERGED]
    assert res.terminated.tolist() == [True, False, True, True]
    assert res.terms["crash"].tolist() == [1, 0, 1, 1]
    assert np.isclose(res.reward[0], Reward().crash, atol=0.01)
    c = tm.counts()
    assert c["crashes"] == 3 and c["diverged"] == 1 and c["vehicles_alive"] == 1
    # ended vehicles stay ended, get no reward and no visits
    res = tm.step(above(f, 0, n=4), np.zeros((4, 3)), np.full((4, 2), 30.0), np.zeros(4), 1.0)
    assert res.reward[[0, 2, 3]].tolist() == [0, 0, 0] and tm.visits[[0, 2, 3]].tolist() == [0, 0, 0]
    assert tm.visits[1] == 1


def test_burn_out_case_and_winding():
    f = three_flowers()
    tm = model(f, n=3)
    T = np.array([[79.0, 80.5], [60.0, 60.0], [60.0, 60.0]])
    ev = np.array([0, EVENT_BITS["winding_limit"], EVENT_BITS["case_limit"]])
    res = tm.step(np.array([[5, 5, 1], [6, 5, 1], [7, 5, 1]], float), np.zeros((3, 3)), T, ev, DT)
    assert tm.status.tolist() == [Status.BURNT_OUT, Status.BURNT_OUT, Status.AIRBORNE]
    assert res.terms["burnout"].tolist() == [1, 1, 0]
    assert tm.counts()["burnt_out"] == 2 and tm.counts()["peak_case_temp_c"] == 80.5
    tm2 = model(f, n=1, burnout_on_winding_limit=False)
    tm2.step([[6, 5, 1]], np.zeros((1, 3)), [[60, 60]], [EVENT_BITS["winding_limit"]], DT)
    assert tm2.status[0] == Status.AIRBORNE


def test_landing_on_the_hive_and_on_the_ground():
    f = three_flowers()
    tm = model(f, n=3, hives=((0.0, 0.0),), hive_r=0.5)
    pos = np.array([[0.3, 0, 0.1525], [3, 3, 0.1525], [0.1, 0, 1.0]])
    ev = np.array([EVENT_BITS["landed"], 0, 0])
    for _ in range(10):
        tm.step(pos, np.zeros((3, 3)), np.full((3, 2), 50.0), ev, 0.1)
    assert tm.status.tolist() == [Status.ON_HIVE, Status.ON_GROUND, Status.AIRBORNE]
    assert np.isclose(tm.time_on_hive_s[0], 1.0) and tm.time_on_hive_s[1] == 0


def test_reward_terms_weighted_and_summed():
    f = three_flowers()
    tm = model(f, reward=Reward(energy=-2.0, thermal=-1.0, thermal_soft_c=70.0, alive=0.5))
    res = tm.step([[9, 9, 1]], np.zeros((1, 3)), [[75.0, 60.0]], [0], 0.1, [[0.4, 0.6]])
    assert np.isclose(res.terms["energy"][0], 0.1) and np.isclose(res.terms["thermal"][0], 0.5)
    assert np.isclose(res.reward[0], -2.0 * 0.1 - 1.0 * 0.5 + 0.5 * 0.1)
    assert np.isclose(tm.energy_j[0], 0.1) and np.isclose(tm.reward_total[0], res.reward[0])


@pytest.mark.parametrize("F", [400, 4000])   # a small field and a dense one (about 80 flowers in each x band)
def test_flowers_at_matches_brute_force_and_is_vectorised(F):
    rng = np.random.default_rng(5)
    N = 3000
    pos_f = np.column_stack([rng.uniform(0, 30, (F, 2)), rng.uniform(0.2, 0.8, F)])
    f = FlowerField.from_arrays(pos_f, rng.integers(0, 3, F), ("a", "b", "c"), radius=rng.uniform(0.05, 0.3, F))
    tm = model(f, n=N)
    j = rng.integers(0, F, N)
    pv = pos_f[j] + np.column_stack([rng.normal(0, 0.15, (N, 2)), HOVER + rng.normal(0, 0.1, N)])
    at = tm.flowers_at(pv)
    dh = np.hypot(pv[:, None, 0] - pos_f[None, :, 0], pv[:, None, 1] - pos_f[None, :, 1])
    ok = (dh <= f.radius[None]) & (np.abs(pv[:, None, 2] - pos_f[None, :, 2] - HOVER) <= 0.15)
    brute = np.where(ok.any(1), np.argmin(np.where(ok, dh, np.inf), 1), -1)
    assert np.array_equal(at, brute) and (at >= 0).sum() > N // 3
    bad = pv.copy()
    bad[:5] = np.nan                                                # non-finite rows and masked rows: at no flower
    mask = np.ones(N, bool)
    mask[5:10] = False
    at2 = tm.flowers_at(bad, mask)
    assert (at2[:10] == -1).all() and np.array_equal(at2[10:], brute[10:])
    t0 = time.perf_counter()
    for _ in range(5):
        tm.step(pv, np.zeros((N, 3)), np.full((N, 2), 30.0), np.zeros(N), DT)
    assert (time.perf_counter() - t0) / 5 < 0.2                     # 3000 vehicles x 4000 flowers per step


# ---------------------------------------------------------------------------------------------- field and wind
def test_flower_generation_seeded_in_field_and_spaced():
    s = load_scenario("pollination")
    a, b = generate_flowers(s), generate_flowers(s)
    assert np.array_equal(a.pos, b.pos) and np.array_equal(a.species, b.species)
    c = generate_flowers(s, seed=99)
    assert not np.array_equal(a.pos, c.pos)
    X, Y = s.world.field_size_m
    assert np.all((a.pos[:, 0] >= 0) & (a.pos[:, 0] <= X) & (a.pos[:, 1] >= 0) & (a.pos[:, 1] <= Y))
    first = a.pos[:30, :2]                                          # patch 0, min_spacing 0.3 m
    d = np.hypot(*(first[:, None] - first[None]).transpose(2, 0, 1)) + np.eye(30) * 9
    assert d.min() >= 0.3
    lo, hi = s.flowers.patches[0].height_m
    assert np.all((a.pos[:30, 2] >= lo) & (a.pos[:30, 2] <= hi))
    assert np.all(a.radius == 0.15) and set(a.species_names) == {"clover", "phacelia"}


def test_orchard_rows_species_by_row():
    s = load_scenario("orchard_wind")
    f = generate_flowers(s)
    p = s.flowers.patches[0]
    per_row = p.plants_per_row * p.flowers_per_plant
    sp = f.species.reshape(p.n_rows, per_row)
    assert np.all(sp == sp[:, :1])                                  # one species per row
    names = [f.species_names[i] for i in sp[:, 0]]
    assert names == ["apple", "apple", "crab_apple"] * 2


def test_initial_positions_on_the_pads_and_apart():
    s = load_scenario("large_field")
    p = initial_positions(s, 0.1525)
    d = np.hypot(*(p[:, None, :2] - p[None, :, :2]).transpose(2, 0, 1)) + np.eye(len(p)) * 9
    assert d.min() >= s.swarm.placement.spacing_m - 1e-9
    hub = np.asarray([h.position_m for h in s.hives])
    dist = np.hypot(p[:, None, 0] - hub[None, :, 0], p[:, None, 1] - hub[None, :, 1]).min(1)
    assert np.all(dist <= 1.4 + 1e-9) and np.allclose(p[:, 2], 0.1525)
    counts = np.bincount(np.hypot(p[:, None, 0] - hub[None, :, 0], p[:, None, 1] - hub[None, :, 1]).argmin(1))
    assert counts.tolist() == [60, 60, 60, 60]


def test_wind_model():
    s = load_scenario("orchard_wind")
    w1 = WindField(s.world.wind, seed=4, duration_s=200, field_size_m=s.world.field_size_m)
    w2 = WindField(s.world.wind, seed=4, duration_s=200, field_size_m=s.world.field_size_m)
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(0, 24, (200, 2)), rng.uniform(0.5, 3, 200)])
    assert np.array_equal(w1.at(pts, 17.3), w2.at(pts, 17.3))
    # turbulence RMS per component ~ intensity (statistics over space and time)
    tu = np.concatenate([w1.turbulence(pts, t) for t in np.arange(0, 200, 2.0)])
    assert np.allclose(tu.std(0), s.world.wind.turbulence.intensity_mps, rtol=0.3)
    # gusts: 1-cosine, within the peak, carried downwind at the steady speed
    g = s.world.wind.gusts
    ts = np.arange(0, 200, 0.05)
    p0 = np.array([[12.0, 12.0, 1.0]])
    p1 = p0 + [2.0, 0, 0]                                           # 2 m downwind of the centre
    g0 = np.array([w1.gust(p0, t)[0] for t in ts])
    g1 = np.array([w1.gust(p1, t)[0] for t in ts])
    assert np.abs(g0[:, :2]).max() > 0.1 and np.linalg.norm(g0, axis=1).max() <= 2 * g.speed_mps * (1 + g.vertical_fraction)
    lag = np.argmax([np.dot(g0[:len(ts) - k, 0], g1[k:, 0]) for k in range(0, 400)]) * 0.05
    assert abs(lag - 2.0 / 0.2) < 0.2
    calm = WindField(load_scenario("hover").world.wind, seed=1, duration_s=10)
    assert np.all(calm.at(pts, 3.0) == 0.0)


def test_wind_of_many_fields_in_one_call():
    """WindField.at_many (the vectorised env's copies) gives each field's rows exactly as `at` gives
    them for that field alone, and its written-out turbulence is the matrix form of the model."""
    s = load_scenario("orchard_wind")
    fields = [WindField(s.world.wind, seed=k, duration_s=200, field_size_m=s.world.field_size_m) for k in (4, 5, 6)]
    rng = np.random.default_rng(1)
    pos = [np.column_stack([rng.uniform(0, 24, (n, 2)), rng.uniform(0.5, 3, n)]) for n in (7, 1, 20)]
    times = [17.3, 0.0, 120.05]
    both = WindField.at_many(fields, pos, times)
    assert np.array_equal(both, np.concatenate([f.at(p, t) for f, p, t in zip(fields, pos, times)]))
    for f, p, t in zip(fields, pos, times):
        ref = f.t_scale * np.cos((p - f.steady * t) @ f.k.T + f.w * t + f.phase) @ f.a
        assert np.allclose(f.turbulence(p, t), ref, rtol=0, atol=1e-14)
    # fields of equal row counts go through the batched C++ call: each field's rows as alone, and as
    # the NumPy twin computes them (up to rounding)
    from fwmav_swarm.pollination.wind import _turbulence_many, _turbulence_numpy
    same = [np.column_stack([rng.uniform(0, 24, (9, 2)), rng.uniform(0.5, 3, 9)]) for _ in fields]
    tm = [17.3, 0.0, 580.05]
    batched = _turbulence_many(fields, same, tm)
    assert np.array_equal(batched, np.concatenate([f.turbulence(p, t) for f, p, t in zip(fields, same, tm)]))
    np.testing.assert_allclose(batched, _turbulence_numpy(fields, same, tm), rtol=0, atol=1e-14)
    calm = WindField(load_scenario("hover").world.wind, seed=1, duration_s=10)
    mixed = WindField.at_many([fields[0], calm], pos[:2], times[:2])
    assert np.array_equal(mixed[:7], fields[0].at(pos[0], times[0])) and np.all(mixed[7:] == 0.0)


def test_a_field_without_flowers():
    f = FlowerField.from_arrays(np.zeros((0, 3)), 0, ("rose",))
    tm = model(f, n=2)
    res = tm.step(np.array([[1, 1, 1], [2, 2, 1]], float), np.zeros((2, 3)), np.full((2, 2), 30.0), np.zeros(2), DT)
    assert res.visits.tolist() == [-1, -1] and tm.counts()["flowers_total"] == 0


def test_jammed_patch_is_placed_again():
    """The shipped pollination field's dense patches jam the random sequential placement for some
    seeds (24 of seeds 0-119 before the retry): those seeds now place, with the patches' minimum
    spacing kept."""
    import dataclasses
    from fwmav_swarm.pollination.scenario import load_scenario
    from fwmav_swarm.pollination.task import generate_flowers
    from scipy.spatial.distance import pdist
    scn = load_scenario("pollination")
    for s in (7, 10, 11, 22, 30):              # the first seeds that jammed
        f = generate_flowers(dataclasses.replace(scn, simulation=dataclasses.replace(scn.simulation, seed=s)))
        assert f.n == sum(p.count for p in scn.flowers.patches) + len(scn.flowers.explicit)
        start = len(scn.flowers.explicit)
        for p in scn.flowers.patches:
            xy = f.pos[start:start + p.count, :2]
            assert pdist(xy).min() >= p.min_spacing_m - 1e-12
            start += p.count


def test_useful_flowers_follow_the_visit_rules():
    """A flower is useful while a visit there would pick up (carrying none of its species) or deliver
    (carrying its species from another flower), and is not pollinated and not the one just visited."""
    f = three_flowers()
    tm = model(f)
    r = Runner(tm)
    assert tm.useful_flowers().tolist() == [[True, True, True]]        # empty: a pickup anywhere
    r.hold(above(f, 0), 1.0)                                          # picked up at A, still latched there
    assert tm.useful_flowers().tolist() == [[False, True, True]]      # A: own pollen; C: tulip pickup
    r.hold(above(f, 1), 1.0)                                          # B pollinated with A's pollen
    assert tm.flower_pollinated[1]
    assert tm.useful_flowers().tolist() == [[True, False, True]]      # B's pollen makes A useful again


def test_approach_term_pays_progress_to_the_nearest_useful_flower():
    f = three_flowers()
    tm = model(f, reward=Reward(approach=2.0))
    start = above(f, 0) + [0.0, 1.0, 0.0]                             # 1 m from A's visit point
    res = tm.step(start, np.zeros((1, 3)), np.full((1, 2), 30.0), np.zeros(1), DT)
    assert res.terms["approach"][0] == 0.0                           # no previous position yet
    res = tm.step(start - [0.0, 0.25, 0.0], np.zeros((1, 3)), np.full((1, 2), 30.0), np.zeros(1), DT)
    assert res.terms["approach"][0] == pytest.approx(0.25) and res.reward[0] == pytest.approx(0.5)
    res = tm.step(start, np.zeros((1, 3)), np.full((1, 2), 30.0), np.zeros(1), DT)
    assert res.terms["approach"][0] == pytest.approx(-0.25)          # moving away costs as much
    # completing a visit (A stops being useful) costs nothing: judged with the flowers useful at the step's start
    r = Runner(tm)
    res = r.hold(above(f, 0), 1.0)
    assert tm.visits[0] == 1 and all(x.terms["approach"][0] >= -1e-12 for x in res[1:])
    # off by default
    tm0 = model(f)
    Runner(tm0).hold(start, 0.1)
    assert tm0.step(start - 0.1, np.zeros((1, 3)), np.full((1, 2), 30.0), np.zeros(1), DT).terms["approach"][0] == 0.0


def test_approach_term_teaches_a_hot_vehicle_to_land_and_cool():
    """approach_land_above_c: at or above it the approach term pays height lost towards the resting
    height (and not progress to a flower); approach_rest_above_c: a vehicle resting while that warm
    gets no approach term for taking off."""
    f = three_flowers()
    tm = model(f, reward=Reward(approach=2.0, approach_land_above_c=68.0, approach_rest_above_c=45.0))
    rest = tm.rest_height_m
    start = above(f, 0) + [0.0, 1.0, 0.0]                             # 1 m from A's visit point
    hot, warm, cool = (np.full((1, 2), T) for T in (70.0, 50.0, 30.0))
    tm.step(start, np.zeros((1, 3)), cool, np.zeros(1), DT)
    res = tm.step(start - [0.0, 0.25, 0.0], np.zeros((1, 3)), cool, np.zeros(1), DT)
    assert res.terms["approach"][0] == pytest.approx(0.25)            # cool: towards the flower, as before
    p = start - [0.0, 0.25, 0.0]
    res = tm.step(p - [0.0, 0.25, 0.1], np.zeros((1, 3)), hot, np.zeros(1), DT)
    assert res.terms["approach"][0] == pytest.approx(0.1)             # hot: only the 0.1 m of descent counts
    p = p - [0.0, 0.25, 0.1]
    res = tm.step(p + [0.0, 0.0, 0.2], np.zeros((1, 3)), hot, np.zeros(1), DT)
    assert res.terms["approach"][0] == pytest.approx(-0.2)            # climbing while hot costs
    ground = np.array([[p[0, 0], p[0, 1], rest]])
    tm.step(ground + [0.0, 0.0, 0.05], np.zeros((1, 3)), hot, np.zeros(1), DT)
    res = tm.step(ground - [0.0, 0.0, 0.001], np.zeros((1, 3)), hot, np.zeros(1), DT)
    assert res.terms["approach"][0] == pytest.approx(0.05)            # down to the resting height, no further
    for _ in range(3):                                                # landed: status on the ground
        tm.step(ground, np.zeros((1, 3)), warm, np.zeros(1), DT)
    res = tm.step(ground + [0.0, -0.2, 0.3], np.zeros((1, 3)), warm, np.zeros(1), DT)
    assert res.terms["approach"][0] == 0.0                            # taking off while warm earns nothing
    tm.step(ground, np.zeros((1, 3)), cool, np.zeros(1), DT)
    tm.step(ground, np.zeros((1, 3)), cool, np.zeros(1), DT)
    res = tm.step(ground + [0.0, -0.2, 0.3], np.zeros((1, 3)), cool, np.zeros(1), DT)
    assert res.terms["approach"][0] > 0.1                             # cooled: the flower pays again


def test_hover_term_pays_closeness_to_the_point_above_the_nearest_hive():
    f = three_flowers()
    tm = model(f, hives=((0.0, 0.0), (3.0, 0.0)), reward=Reward(hover=2.0, alive=0.0, energy=0.0, thermal=0.0),
               hover_point_height_m=0.8, hover_point_radius_m=0.5)
    T, ev = np.full((1, 2), 30.0), np.zeros(1)
    res = tm.step(np.array([[3.0, 0.0, 0.8]]), np.zeros((1, 3)), T, ev, DT)     # at the point over hive 2
    assert res.terms["hover"][0] == pytest.approx(DT) and res.reward[0] == pytest.approx(2.0 * DT)
    res = tm.step(np.array([[0.3, 0.0, 1.2]]), np.zeros((1, 3)), T, ev, DT)     # 0.5 m from hive 1's point
    assert res.terms["hover"][0] == pytest.approx(0.0, abs=1e-12)
    res = tm.step(np.array([[0.0, 0.1, 0.8]]), np.zeros((1, 3)), T, ev, DT)
    assert res.terms["hover"][0] == pytest.approx(0.8 * DT)
    # off by default
    assert model(f).step(np.array([[0.0, 0.0, 0.8]]), np.zeros((1, 3)), T, ev, DT).terms["hover"][0] == 0.0


def test_geofence_ends_a_vehicle_as_crashed():
    f = three_flowers()
    T, ev, v0 = np.full((3, 2), 30.0), np.zeros(3), np.zeros((3, 3))
    pos = np.array([[0.0, 0.0, 2.5], [1.6, 0.0, 1.0], [1.0, 0.0, 1.0]])   # above the ceiling, outside, inside
    tm = model(f, n=3, reward=Reward(crash=-7.0, energy=0.0, thermal=0.0), geofence_height_m=2.0, geofence_radius_m=1.5)
    res = tm.step(pos, v0, T, ev, DT)
    assert res.terminated.tolist() == [True, True, False]
    assert tm.status.tolist()[:2] == [Status.CRASHED, Status.CRASHED] and res.reward[0] == pytest.approx(-7.0)
    assert not model(f, n=3).step(pos, v0, T, ev, DT).terminated.any()       # off by default


def test_copies_in_one_model_equal_separate_models():
    """TaskModel(copies=E) over E flower fields equals E separate models fed the same arrays, bitwise:
    rewards and every reward term, terminations, visits, and the whole state (vehicles flying between
    their own copy's flowers, dwelling, colliding, one crash and one burn-out); a copy put back by
    load_copy starts afresh while the others go on; views read their copy's rows."""
    scn = load_scenario("pollination", {"swarm.n_vehicles": 5, "task.reward.approach": 0.5})
    E, N = 3, 5
    fields = [generate_flowers(load_scenario("pollination", {"simulation.seed": 10 + e})) for e in range(E)]
    F = fields[0].n
    single = [TaskModel.from_scenario(scn, f) for f in fields]
    multi = TaskModel.from_scenario(scn, FlowerField.concat(fields), copies=E)
    rng = np.random.default_rng(4)
    target = rng.integers(0, F, (E, N))
    target[:, 1] = target[:, 0]                      # two vehicles of each copy share a flower: contact
    pos = np.stack([f.pos[target[e]] + [0, 0, HOVER] for e, f in enumerate(fields)])   # (E, N, 3)
    visits = 0
    for k in range(600):
        if k % 70 == 69:                             # on to another flower of the same species (deliveries)
            for e, f in enumerate(fields):
                for i in range(N):
                    same = np.flatnonzero(f.species == f.species[target[e, i]])
                    target[e, i] = rng.choice(same[same != target[e, i]]) if same.size > 1 else target[e, i]
        goal = np.stack([f.pos[target[e]] + [0, 0, HOVER] for e, f in enumerate(fields)])
        step = np.clip(goal - pos, -0.1, 0.1)
        pos = pos + step + rng.normal(0, 1e-3, pos.shape)
        vel = step / DT
        T = np.full((E, N, 2), 50.0)
        T[1, 3] = 85.0 if k == 200 else 50.0          # burn-out of copy 1's vehicle 3
        ev = np.zeros((E, N), np.int64)
        if k == 150:
            ev[2, 4] = EVENT_BITS["crashed"]
        p = rng.uniform(0.5, 1.0, (E, N, 2))
        if k == 250:                                  # copy 0 starts again, on another field
            fields[0] = generate_flowers(load_scenario("pollination", {"simulation.seed": 99}))
            target[0] = rng.integers(0, F, N)
            pos[0] = fields[0].pos[target[0]] + [0, 0, HOVER]
            single[0] = TaskModel.from_scenario(scn, fields[0])
            multi.load_copy(0, TaskModel.from_scenario(scn, fields[0]))
            fresh = TaskModel.from_scenario(scn, FlowerField.concat(fields), copies=E)
            assert all(np.array_equal(a, b) for a, b in zip(multi._x_index(), fresh._x_index()))
        rm = multi.step(pos.reshape(-1, 3), vel.reshape(-1, 3), T.reshape(-1, 2), ev.reshape(-1), DT, p.reshape(-1, 2))
        for e in range(E):
            rs = single[e].step(pos[e], vel[e], T[e], ev[e], DT, p[e])
            rows = slice(e * N, (e + 1) * N)
            assert np.array_equal(rm.reward[rows], rs.reward), (k, e)
            for name in rs.terms:
                assert np.array_equal(rm.terms[name][rows], rs.terms[name]), (k, e, name)
            assert np.array_equal(rm.visits[rows], rs.visits) and np.array_equal(rm.terminated[rows], rs.terminated)
            mine = rm.pollinated[multi._fcopy[rm.pollinated] == e] - e * F
            assert np.array_equal(np.sort(mine), np.sort(rs.pollinated)), (k, e)
            visits += int((rs.visits >= 0).sum())
    for e in range(E):
        v = multi.view(e, fields[e])
        for key in TaskModel._VEHICLE_STATE + TaskModel._FLOWER_STATE:
            assert np.array_equal(getattr(v, key), getattr(single[e], key), equal_nan=True), (e, key)
        assert np.array_equal(v.useful_flowers(), single[e].useful_flowers())
        assert multi.collisions_total[e] == single[e].collisions_total and multi.time[e] == single[e].time
    assert visits > 20 and multi.flower_pollinated.sum() > 0 and multi.collisions_total.sum() > 0
    with pytest.raises(ValueError, match="copies: expected a positive integer"):
        TaskModel.from_scenario(scn, fields[0], copies=0)
    with pytest.raises(ValueError, match="copies: 2 copies need a multiple of 2 flowers"):
        TaskModel.from_scenario(scn, FlowerField.concat([fields[0]] * 2 + [fields[1].__class__.from_arrays([[0, 0, 0.5]], [0], fields[0].species_names)]), copies=2)
    assert multi.status[1 * N + 3] == Status.BURNT_OUT and multi.status[2 * N + 4] == Status.CRASHED


def test_contact_pairs_kernel_equals_the_kd_tree():
    """The task model's vehicle contacts (every pair of a copy's live vehicles within 2 collision
    radii, C++ `_engine.close_pairs`) are the pairs scipy's cKDTree.query_pairs finds, copy by copy:
    random swarms and a grid whose neighbours sit exactly at the contact distance (included)."""
    from scipy.spatial import cKDTree

    from fwmav_swarm import _engine
    rng = np.random.default_rng(4)
    d = 0.09
    grid = np.stack(np.meshgrid(np.arange(5) * d, np.arange(4) * d, [1.0], indexing="ij"), -1).reshape(-1, 3)
    for pts_copy in ([rng.uniform(0, 0.5, (30, 3)) for _ in range(6)], [grid + 0.3, grid * 1.0000001, grid]):
        pts = np.concatenate(pts_copy)
        group = np.repeat(np.arange(len(pts_copy)), [len(p) for p in pts_copy])
        got = {tuple(p) for p in _engine.close_pairs(pts, group, d * d).tolist()}
        want, start = set(), 0
        for p in pts_copy:
            want |= {(start + a, start + b) for a, b in cKDTree(p).query_pairs(d, output_type="ndarray").tolist()}
            start += len(p)
        assert got == want and len(want) > 10


def test_useful_flowers_cpp_equals_numpy_twin():
    """TaskModel.useful_flowers and the approach reward's nearest useful distance in C++ against their
    NumPy twins, over E copies with random loads (empty,
    below and above the 1e-12 threshold, full), mixed and single-source pollen, latched vehicles,
    pollinated and emptied flowers: all flowers (None) and chosen ones (idx)."""
    scn = load_scenario("pollination", {"swarm.n_vehicles": 7})
    E, N = 3, 7
    fields = [generate_flowers(load_scenario("pollination", {"simulation.seed": 20 + e})) for e in range(E)]
    F = fields[0].n
    tm = TaskModel.from_scenario(scn, FlowerField.concat(fields), copies=E)
    rng = np.random.default_rng(9)
    S = tm.load.shape[1]
    cap = scn.task.vehicle_pollen_capacity
    for trial in range(20):
        tm.load[:] = rng.choice([0.0, 1e-13, 1e-11, 0.5, cap / S], size=(E * N, S))
        tm.load_mixed[:] = rng.random((E * N, S)) < 0.3
        tm.load_source[:] = rng.integers(-1, F, (E * N, S))
        tm.latched[:] = rng.random(E * N) < 0.3
        tm.dwell_flower[:] = np.where(rng.random(E * N) < 0.5, tm.load_source[:, 0], rng.integers(-1, F, E * N))
        tm.flower_pollinated[:] = rng.random(E * F) < 0.3
        tm.flower_pollen[:] = rng.choice([0.0, 1e-13, 1.0], size=E * F)
        idx = rng.integers(0, F, (E * N, 5))
        assert np.array_equal(tm.useful_flowers(), tm._useful_flowers_numpy())
        assert np.array_equal(tm.useful_flowers(idx), tm._useful_flowers_numpy(idx))
        # the approach reward's distance to the nearest useful flower (NaN rows: none useful, NaN position)
        pos = rng.uniform(0, 12, (E * N, 3))
        pos[0] = np.nan
        U = tm.useful_flowers()
        U[1] = False
        got, want = tm._nearest_useful_distance(pos, U), tm._nearest_useful_distance_numpy(pos, U)
        assert np.array_equal(got, want, equal_nan=True) and np.isnan(got[:2]).all() and np.isfinite(got[2:]).any()
    assert tm.useful_flowers().any() and not tm.useful_flowers().all()
    with pytest.raises(ValueError, match="outside the row's copy"):
        tm.useful_flowers(np.full((E * N, 2), F))
