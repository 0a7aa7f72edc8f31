"""refine_jumps: jump speeds resolved below the speed grid from the stored end states.

References: a whole sweep at the fine step (an independent run from the gravity
equilibrium), and a fine continuation from the same stored state through the engine's
single-member path (no vmap, no padding, its own schedule)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._engine.config import SweepConfig
from dualrotor_jax._engine.speed_scan import run_branch
from dualrotor_jax._engine.schedule import make_schedule
from dualrotor_jax._params.batch import as_batch, take_members

COARSE = np.arange(640.0, 921.0, 10.0)  # regions A (jumps near 665, 690 rad/s) and B (825, 895)
FINE = 1.0


@pytest.fixture(scope="module")
def coarse_sweep():
    return dj.sweep(dj.default_params(), COARSE, thermal=False)


@pytest.fixture(scope="module")
def refined(coarse_sweep):
    return dj.refine_jumps(coarse_sweep, "1 rad/s")


@pytest.mark.slow
def test_refined_run_up_jump_equals_a_whole_fine_sweep(coarse_sweep, refined):
    """The run-up leaves the upper branch where that branch ends: a sweep at the fine
    step from the equilibrium finds the same jump speed within one fine step (the
    run-down jump of region A is not compared: its lower branch rattles, and there the
    history and the rounding move the jump by a few rad/s; see the README)."""
    fine = dj.find_jumps(dj.sweep(dj.default_params(), np.arange(640.0, 721.0, FINE), thermal=False))
    a = refined.sel(region="A")
    assert abs(float(a.omega_up) - float(fine.sel(region="A").omega_up)) <= FINE
    assert float(a.omega_up_uncertainty) == pytest.approx(FINE / 2)
    # the refined jump lies inside the coarse bracket it came from
    coarse = dj.find_jumps(coarse_sweep, jump_speed="last")
    lo = float(coarse.sel(region="A").omega_up)
    assert lo < float(a.omega_up) <= lo + 2 * (COARSE[1] - COARSE[0])


def _fine_continuation(ds, start_speed, direction, stop_speed):
    """Continue one branch from its stored end state with the engine's single-member
    scan (the sweep's own windows), returning (speeds, dynamic load)."""
    params, _ = as_batch(dj.default_params())
    step = FINE if stop_speed > start_speed else -FINE
    speeds = np.arange(start_speed + step, stop_speed + step / 2, step)
    sched = make_schedule(params, np.sort(speeds), SweepConfig())
    order = np.argsort(speeds)
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    arrays = (np.asarray(sched["speeds"])[rank],) + tuple(  # the one member's own windows
        np.asarray(sched[k], np.float64)[rank, 0] for k in ("n_settle", "dt_settle", "n_record", "dt_record"))
    state = ds.end_state.sel(direction=direction, speed=start_speed).values
    import jax
    import jax.numpy as jnp

    with jax.enable_x64(True):
        one = take_members(params, [0])
        one = jax.tree.map(lambda x: x[0], one)
        carry = (jnp.asarray(state[:16]), jnp.asarray(state[16:]), jnp.zeros((), jnp.int32))
        # a vmap of one, as every lone member runs (it rounds as in a batch: the lower
        # branches rattle and amplify rounding, so the arithmetic must be the same)
        lone = jax.tree.map(lambda x: jnp.stack([x]), (one, arrays, carry))
        _, out = jax.jit(jax.vmap(lambda p, a, c: run_branch(p, a, int(one.bearing.Nb), 1e-3, c)))(*lone)
    return speeds, np.asarray(out[2][0])


def _largest_step(speeds, values, direction):
    """Midpoint of the fine interval with the largest change in the direction the jump
    goes (run-up: a drop, run-down: a rise); speeds in the order of travel."""
    change = np.diff(values)
    k = int(np.argmin(change)) if direction == "up" else int(np.argmax(change))
    return 0.5 * (speeds[k] + speeds[k + 1])


@pytest.mark.parametrize("direction", ["up", "down"])
def test_refined_jumps_equal_a_fine_continuation_from_the_same_state(coarse_sweep, refined, direction):
    """Region B: the refined jump speed equals that of a fine sweep over the bracket
    from the same stored state, through the engine's single-branch scan."""
    name = f"omega_{direction}"
    start = float(dj.find_jumps(coarse_sweep, jump_speed="last").sel(region="B")[name])
    sign = 1.0 if direction == "up" else -1.0
    s, v = _fine_continuation(coarse_sweep, start, direction, start + sign * 20.0)
    before = float(coarse_sweep.dynamic_load.sel(direction=direction, speed=start))
    s, v = np.concatenate([[start], s]), np.concatenate([[before], v])
    assert abs(_largest_step(s, v, direction) - float(refined.sel(region="B")[name])) <= FINE


def test_refined_width_and_record(coarse_sweep, refined):
    coarse = dj.find_jumps(coarse_sweep)
    for region in ("A", "B"):
        a, c = refined.sel(region=region), coarse.sel(region=region)
        assert float(a.bistable_width) == pytest.approx(float(a.omega_up) - float(a.omega_down))
        # each jump within whole fine steps (one, or a few where it is composite),
        # inside the coarse bracket's half-width; the width's the sum of both
        halves = [float(a[f"omega_{d}_uncertainty"]) for d in ("up", "down")]
        for half in halves:
            assert FINE / 2 <= half <= 5.0 and (2 * half / FINE) == pytest.approx(round(2 * half / FINE))
        assert float(a.bistable_width_uncertainty) == pytest.approx(sum(halves))
        assert float(a.jump_up) > 0 and float(a.jump_down) > 0
        for name in ("omega_up", "omega_down"):  # within the coarse interval the jump spans, or next to it
            assert abs(float(a[name]) - float(c[name])) <= 10.0 + FINE
    assert refined.omega_up_uncertainty.attrs["units"] == "rad/s"
    record = __import__("json").loads(refined.attrs["jump_refinement"])
    assert record["resolution_rad_s"] == FINE and record["unresolved"] == 0


def test_refuses_what_it_cannot_refine(coarse_sweep):
    with pytest.raises(dj.InputError, match="end_state"):
        dj.refine_jumps(coarse_sweep.drop_vars("end_state"))
    with pytest.raises(dj.InputError, match="resolution"):
        dj.refine_jumps(coarse_sweep, "0 rad/s")
    with pytest.raises(dj.InputError, match="dynamic variable"):
        dj.refine_jumps(coarse_sweep, 1.0, var="T_r")
    with pytest.raises(TypeError):
        dj.refine_jumps(coarse_sweep.dynamic_load)


def test_study_file_jump_resolution(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[speeds]\nstart = 600\nstop = 700\nstep = 10\n[jumps]\nresolution = "2 rad/s"\n')
    study = dj.read_study(f)
    assert study.jump_resolution == 2.0
    assert dj.StudyDefinition.from_record(study.to_record()).jump_resolution == 2.0
    p = tmp_path / "plain.toml"
    p.write_text("[speeds]\nstart = 600\nstop = 700\nstep = 10\n")
    plain = dj.read_study(p)
    assert plain.digest() == study.digest()  # a refinement does not change the dynamics
    f.write_text('[speeds]\nstart = 600\nstop = 700\nstep = 10\n[jumps]\nresolution = -1\n')
    with pytest.raises(dj.InputError, match=r"\[jumps\] resolution"):
        dj.read_study(f)


def test_cli_refines_the_jumps_of_a_run_and_of_a_file(tmp_path, capsys):
    from dualrotor_jax._cli.main import main

    study = tmp_path / "a.toml"
    study.write_text('[speeds]\nstart = 660\nstop = 700\nstep = 10\n[solver]\nsettle_time = "0.1 s"\n'
                     'record_revolutions = 6\n[jumps]\nresolution = "2 rad/s"\n')
    out = tmp_path / "a.h5"
    assert main(["run", str(study), "-o", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "refined to 2 rad/s" in text and "omega_up_uncertainty" in text
    assert main(["info", str(out), "--refine-jumps", "5 rad/s"]) == 0
    assert "refined to 5 rad/s" in capsys.readouterr().out
    assert main(["info", str(out), "--refine-jumps", "-1"]) == 2
    assert main(["info", str(out), "--refine-jumps", "5"]) == 0  # a bare number is rad/s
    assert main(["info", str(out), "--refine-jumps", "5", "--replicas", "2"]) == 0
    assert "over 2 replicas" in capsys.readouterr().out
    assert main(["info", str(out), "--refine-jumps", "5", "--replicas", "0"]) == 2


@pytest.mark.slow
def test_a_one_at_a_time_study_is_refined_in_one_batch():
    """Every group of a DataTree is refined (one batch for all), each within one fine
    step of the group refined alone."""
    cfg = dj.SweepConfig(settle_time=0.1, record_revolutions=6)
    tree = dj.run_study({"e1": ["3 um", "4 um"], "e2": ["3 um"]}, np.arange(650.0, 711.0, 10.0),
                        mode="one-at-a-time", config=cfg)
    refined = dj.refine_jumps(tree, 2.0)
    assert set(refined.children) == {"e1", "e2"}
    assert refined.attrs["study_digest"] == tree.attrs["study_digest"]
    alone = dj.refine_jumps(tree["e1"].to_dataset(), 2.0)
    both = refined["e1"].to_dataset()
    assert "omega_up_uncertainty" in both
    for name in ("omega_up", "omega_down"):
        a, b = alone[name].values, both[name].values
        assert np.array_equal(np.isnan(a), np.isnan(b))
        assert np.all(np.abs(a - b)[~np.isnan(a)] <= 2.0)


@pytest.mark.slow
def test_a_zip_study_and_a_batch_are_refined_point_by_point():
    """Grid dims of every kind (zip points, batch members) keep their labels; a zip
    study repeats the steps along its points."""
    cfg = dj.SweepConfig(settle_time=0.1, record_revolutions=6)
    speeds = np.arange(650.0, 711.0, 10.0)
    z = dj.run_study({"e1": ["3 um", "4 um"], "delta0": ["10 um", "8 um"]}, speeds, mode="zip", config=cfg)
    refined = dj.refine_jumps(z, 2.0, jump_speed="last")
    assert refined.omega_up.dims == ("point", "region")
    assert list(refined.e1.values) == list(z.e1.values)
    b = dj.sweep([dj.default_params(), dj.default_params(Nb=20)], speeds, config=cfg, thermal=False)
    assert dj.refine_jumps(b, 2.0).omega_up.dims == ("member", "region")


def test_a_refine_job_does_not_depend_on_its_batch(coarse_sweep):
    """A branch continued alone (a vmap of one) and inside a batch of 41
    with other parameters and starting states: bitwise the same outputs, as a sweep's
    member is (so a study's refine batch refines a point as its lone refine does)."""
    from dualrotor_jax._engine.branches import continue_branches
    from dualrotor_jax._engine.config import member_schedule

    config = SweepConfig(settle_time=0.05, record_revolutions=4)
    base = dj.default_params()
    members = [base, base.replace(e1=4e-6), base.replace(Nb=20, lam=1.25)]
    starts = [coarse_sweep.end_state.sel(direction=d, speed=w).values for d, w in (("up", 700.0), ("down", 660.0), ("up", 840.0))]
    speeds = np.array([701.0, 702.0, 703.0])

    def jobs(index):
        batch = dj.stack_params([members[i] for i in index])
        windows = member_schedule(config, speeds, batch.operating.lam, batch.bearing.Nb, batch.bearing.r_i, batch.bearing.r_o)
        schedules = {"speeds": np.tile(speeds, (len(index), 1))}
        schedules.update({k: w.T for k, w in zip(("n_settle", "dt_settle", "n_record", "dt_record"), windows)})
        return continue_branches(batch, schedules, np.stack([starts[i] for i in index]), config, n_max=24)

    alone, together = jobs([0]), jobs([1, 2] * 20 + [0])  # 41 jobs, the lone one last
    for name in ("dynamic_load", "amplitude_lp", "end_state", "status"):
        np.testing.assert_array_equal(together[name][-1], alone[name][0], err_msg=name)


# -- jump ensembles ---------------------------------------------------------------------
SHORT = SweepConfig(settle_time=0.05, record_revolutions=4)


@pytest.fixture(scope="module")
def short_sweep():
    return dj.sweep(dj.default_params(), np.arange(650.0, 711.0, 10.0), config=SHORT, thermal=False)


@pytest.fixture(scope="module")
def replicated(short_sweep):
    return dj.refine_jumps(short_sweep, 2.0, replicas=3, seed=7)


def test_the_perturbation_is_small_and_documented():
    """Replica 0 is the stored state; the others move x1, y1, x2, y2 by at most
    1e-4 delta0 (1e-9 m at the defaults) and their velocities by 1e-4 delta0 omega1,
    nothing else; the same key draws the same states, another seed others."""
    from dualrotor_jax._analysis.ensemble import PERTURBATION, perturbed_starts

    state = np.linspace(-1.0, 1.0, 19) * 1e-5
    delta0, omega = 1e-5, 700.0
    starts = perturbed_starts(state, delta0, omega, 50, (0, 1, 0, 1))
    np.testing.assert_array_equal(starts[0], state)
    moved = starts[1:] - state
    assert PERTURBATION * delta0 == pytest.approx(1e-9)
    assert np.all(np.abs(moved[:, [0, 1, 4, 5]]) <= 1e-9) and np.all(np.abs(moved[:, [0, 1, 4, 5]]).max(axis=0) > 5e-10)
    assert np.all(np.abs(moved[:, [8, 9, 12, 13]]) <= 1e-9 * omega)
    untouched = [i for i in range(19) if i not in (0, 1, 4, 5, 8, 9, 12, 13)]
    assert not np.any(moved[:, untouched])
    np.testing.assert_array_equal(perturbed_starts(state, delta0, omega, 50, (0, 1, 0, 1)), starts)
    assert not np.array_equal(perturbed_starts(state, delta0, omega, 50, (1, 1, 0, 1)), starts)


def test_replica_zero_is_the_single_refinement_bitwise(short_sweep, replicated):
    """``replicas=1`` is the refinement from the stored state alone; in an ensemble
    replica 0 is that same continuation, bitwise, whatever runs beside it."""
    single = dj.refine_jumps(short_sweep, 2.0)
    assert "replica" not in single.dims
    for name in ("omega_up", "omega_down", "bistable_width", "jump_up", "jump_down", "omega_up_uncertainty"):
        np.testing.assert_array_equal(replicated[name].isel(replica=0).values, single[name].values, err_msg=name)


def test_an_ensemble_carries_its_interval_seed_and_size(replicated):
    import json

    assert replicated.omega_down.dims == ("region", "replica") and replicated.sizes["replica"] == 3
    record = json.loads(replicated.attrs["jump_refinement"])
    assert record["replicas"] == 3 and record["seed"] == 7 and record["perturbation_of_delta0"] == 1e-4
    for name in ("omega_up", "omega_down", "bistable_width"):
        values = replicated[name].values
        lo, med, hi = (replicated[f"{name}_{q}"].values for q in ("q05", "median", "q95"))
        found = ~np.all(np.isnan(values), axis=-1)
        values, lo, med, hi = values[found], lo[found], med[found], hi[found]
        assert np.all(np.nanmin(values, -1) <= lo) and np.all(lo <= med)
        assert np.all(med <= hi) and np.all(hi <= np.nanmax(values, -1))
        np.testing.assert_array_equal(med, np.nanmedian(values, -1))
    for d in ("up", "down"):  # deterministic: every replica within one fine step
        v = replicated[f"omega_{d}"].values
        found = ~np.all(np.isnan(v), axis=-1)
        spread = np.full(found.shape, np.inf)
        spread[found] = np.nanmax(v[found], -1) - np.nanmin(v[found], -1)
        np.testing.assert_array_equal(replicated[f"omega_{d}_deterministic"].values, spread <= 2.0)


def test_the_branches_split_over_threads_are_the_batch_run_at_once(short_sweep, monkeypatch):
    """The ensemble's threaded run (equal shards, the last padded; two per thread where
    a shard holds at most two branches) gives every branch bitwise what one batch
    gives it."""
    from dualrotor_jax._analysis import shards
    from dualrotor_jax._analysis.ensemble import perturbed_starts, run_branches
    from dualrotor_jax._engine.config import member_schedule

    base = dj.default_params()
    state = short_sweep.end_state.sel(direction="up", speed=700.0).values
    starts = perturbed_starts(state, 1e-5, 700.0, 5, (0, 0, 0, 0))
    speeds = np.array([701.0, 702.0])
    batch = dj.stack_params([base] * 5)
    windows = member_schedule(SHORT, speeds, batch.operating.lam, batch.bearing.Nb, batch.bearing.r_i, batch.bearing.r_o)
    schedules = {"speeds": np.tile(speeds, (5, 1)), **{k: w.T for k, w in zip(("n_settle", "dt_settle", "n_record", "dt_record"), windows)}}
    one = run_branches(batch, schedules, starts, SHORT, threads=1)
    monkeypatch.setattr(shards, "BLOCK_BRANCHES", 2)
    np.testing.assert_array_equal(shards.plan_shards(schedules["n_settle"], schedules["n_record"], 2),
                                  [[0, 1], [2, 3], [4, 4], [4, 4]])
    split = run_branches(batch, schedules, starts, SHORT, threads=2)
    for name in ("dynamic_load", "end_state", "status"):
        np.testing.assert_array_equal(split[name], one[name], err_msg=name)


def test_shards_hold_every_branch_and_balance_the_threads():
    """Four jumps of 32 replicas, one with twice the fine speeds of the others: every
    branch is in a shard, the costliest shards come first, similar branches share a
    shard, and the threads finish sooner than with the branches cut in their order."""
    from dualrotor_jax._analysis.shards import _cut, plan_shards, shards_seconds

    lengths = np.repeat([40, 20, 20, 20], 32)
    steps = np.where(np.arange(40)[None, :] < lengths[:, None], 12_000.0, 0.0)  # (branches, speeds)
    steps[lengths == 20] *= 1.2  # faster speeds: more steps per window
    rows = plan_shards(steps, steps, threads=2)
    assert set(rows.ravel()) == set(range(lengths.size))
    cost = [shards_seconds(r[None], steps, steps, 1) for r in rows]
    assert cost == sorted(cost, reverse=True)
    assert all(np.unique(lengths[r]).size == 1 for r in rows)
    in_order = _cut(np.arange(lengths.size), 2)
    assert shards_seconds(rows, steps, steps, 2) < 0.8 * shards_seconds(in_order, steps, steps, 2)


def test_an_ensemble_shows_its_progress(short_sweep, replicated, monkeypatch, capsys):
    """Off a terminal the replicated refinement states its estimate, counts the fine
    speeds of its blocks and ends with a done line; its numbers are those without."""
    import re

    from dualrotor_jax import _progress

    monkeypatch.setattr(_progress, "LINE_INTERVAL_S", 0.0)
    shown = dj.refine_jumps(short_sweep, 2.0, replicas=3, seed=7, progress=True)
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("refine jumps:")]
    assert re.match(r"refine jumps: \d+ chunk\(s\) of \d+ members x \d+ speed steps, estimated \d+", lines[0]), lines
    total = int(re.search(r"x (\d+) speed steps", lines[0]).group(1)) * int(lines[0].split()[2])
    assert re.match(rf"refine jumps: {total}/{total} speed steps, done in \d+ s", lines[-1]), lines
    assert len(lines) > 3  # lines between: the segments' steps
    xr.testing.assert_equal(shown, replicated)


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, 10**9])
def test_refuses_bad_replica_counts_before_compiling(short_sweep, bad):
    with pytest.raises(dj.InputError, match="replicas"):
        dj.refine_jumps(short_sweep, 2.0, replicas=bad)


@pytest.mark.parametrize("replicas, expected", [("8", 8), (None, 1), ("0", None), ("2.5", None), ("true", None)])
def test_study_file_jump_replicas(tmp_path, replicas, expected):
    """``[jumps] replicas``: a whole number >= 1 (default 1), kept in the study's record."""
    f = tmp_path / "s.toml"
    f.write_text("[speeds]\nvalues = [600, 610]\n[jumps]\nresolution = 1\n"
                 + ("" if replicas is None else f"replicas = {replicas}\n"))
    if expected is None:
        with pytest.raises(dj.InputError, match=r"\[jumps\] replicas"):
            dj.read_study(f)
        return
    study = dj.read_study(f)
    assert study.jump_replicas == expected
    assert dj.StudyDefinition.from_record(study.to_record()).jump_replicas == expected


def test_a_replica_is_bitwise_its_continuation_run_alone(short_sweep, replicated):
    """Replica 2 of the run-down jump, continued alone from its perturbed start (a
    batch of one) and located by the same rule: the ensemble's value, bitwise."""
    import json

    from dualrotor_jax._analysis import refine
    from dualrotor_jax._analysis.ensemble import perturbed_starts, run_branches

    plan = refine._plan(short_sweep, 2.0, "dynamic_load", None, {})
    job = next(j for j in plan["jobs"] if j["direction"] == 1)
    member = plan["members"][job["member"]]
    start = perturbed_starts(job["state"], float(member.bearing.delta0), job["s0"], 3,
                             (7, job["member"], job["region"], job["direction"]))[2]
    out = run_branches(dj.stack_params([member]), refine._schedules([job], [member], plan["config"]),
                       start[None], plan["config"], threads=1)
    threshold = json.loads(plan["coarse"].attrs["jump_detection"])
    omega = refine._locate(job, out["dynamic_load"][0], job["v0"], threshold["jump_rtol"], threshold["atol_used"],
                           "midpoint")[0]
    assert omega == float(replicated.omega_down.isel(region=job["region"], replica=2))
