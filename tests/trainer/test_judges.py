"""The Judge extension point (trainer/trials/judges.py): one judge per trial type, picked by TrialSpec.judge."""

from __future__ import annotations

import dataclasses

import pytest

from agent.protocol.perceptors import ForceResistance
from trainer.trials.fitness import PaperTrialJudge, TrackSample, feet_off_ground_fraction, run_challenge_score
from trainer.trials.judges import JUDGES, Judge, RunChallengeJudge, make_judge
from trainer.trials.trial_spec import PAPER_TRIAL, RUN_TRIAL

STANDING = {"lf": ForceResistance("lf", (0.0, 0.0, 0.0), (0.0, 0.0, 20.0)),
            "rf": ForceResistance("rf", (0.0, 0.0, 0.0), (0.0, 0.0, 20.0))}


def test_each_trial_names_a_registered_judge() -> None:
    assert PAPER_TRIAL.judge == "paper" and RUN_TRIAL.judge == "run"
    assert isinstance(make_judge(PAPER_TRIAL, (-21.0, -21.0), 45.0), PaperTrialJudge)
    assert isinstance(make_judge(RUN_TRIAL, (-13.5, 0.0), 0.0), RunChallengeJudge)
    assert set(JUDGES) >= {"paper", "run"}


def test_an_unknown_judge_name_is_refused_with_the_choices() -> None:
    with pytest.raises(ValueError, match="unknown judge 'sprint'.*paper"):
        make_judge(dataclasses.replace(PAPER_TRIAL, judge="sprint"), (0.0, 0.0), 0.0)


def test_the_paper_judge_is_the_paper_trial_judge_with_the_trials_numbers() -> None:
    trial = PAPER_TRIAL.with_duration(10.0)
    judge = make_judge(trial, (-21.0, -21.0), 45.0)
    assert judge == PaperTrialJudge(start_xy=(-21.0, -21.0), start_heading_deg=45.0, duration_s=10.0,
                                    wall_margin_m=trial.wall_margin_m)
    judge.perceive(0.02, STANDING)  # the feet do not count
    assert not judge.wants_perceptions()


def _run(judge: Judge, speed_m_s: float, until_s: float, fall_at_s: float | None = None) -> None:
    """Monitor samples every 0.04 s along +x from (-13.5, 0), feet alternating on the ground."""
    t = 0.02
    while t <= until_s + 1e-9:
        fallen = fall_at_s is not None and t >= fall_at_s
        judge.perceive(t, STANDING if round(t / 0.02) % 3 else {})
        judge.perceive(t + 0.02, STANDING)
        if judge.update(t, (-13.5 + speed_m_s * t, 0.01 * t, 0.1 if fallen else 0.38), 0.2 if fallen else 1.0):
            return
        t = round(t + 0.04, 6)


def test_the_run_judge_scores_like_run_challenge_score_on_the_same_track() -> None:
    judge = make_judge(RUN_TRIAL.with_duration(2.0), (-13.5, 0.0), 0.0)
    assert isinstance(judge, RunChallengeJudge)
    _run(judge, 1.0, 5.0)
    res = judge.result()
    track = judge.track
    assert track[-1].t_s >= 2.0 and len(track) == pytest.approx(2.0 / 0.04, abs=1)
    feet = [f for gt, f in sorted(judge.feet_by_time.items()) if 0.0 < gt <= track[-1].t_s + 1e-6]
    expected = run_challenge_score(track, feet_off_ground_fraction(feet))
    assert res.fitness == expected.score and not res.fell and res.end_reason == "time"
    assert res.distance_m == pytest.approx(track[-1].x_m + 13.5)
    assert res.deviation_m == track[-1].y_m
    assert 0.0 < expected.off_ground_fraction < 1.0


def test_the_run_judge_ends_at_a_fall_and_at_the_finish_line() -> None:
    fell = RunChallengeJudge.for_trial(RUN_TRIAL, (-13.5, 0.0), 0.0)
    _run(fell, 1.0, 20.0, fall_at_s=1.0)
    assert fell.done and fell.result().fell and fell.result().fall_time_s == pytest.approx(1.02)
    fast = RunChallengeJudge.for_trial(RUN_TRIAL, (-13.5, 0.0), 0.0)
    _run(fast, 20.0, 20.0)
    assert fast.done and fast.track[-1].x_m >= 14.5 and not fast.result().fell


def test_the_run_judge_waits_for_the_perceptions_up_to_its_last_frame() -> None:
    judge = RunChallengeJudge(start_xy=(-13.5, 0.0), duration_s=20.0)
    judge.perceive(0.46, STANDING)
    judge.update(0.5, (-13.0, 0.0, 0.38), 1.0)
    assert judge.wants_perceptions()
    judge.perceive(0.48, STANDING)
    assert judge.wants_perceptions()
    judge.perceive(0.5, STANDING)
    assert not judge.wants_perceptions()


def test_an_empty_run_scores_from_the_start() -> None:
    res = RunChallengeJudge(start_xy=(-13.5, 0.0), duration_s=20.0).result()
    assert res.distance_m == 0.0 and res.sim_time_s == 0.0 and not res.fell
    assert res.fitness == run_challenge_score([TrackSample(0.0, -13.5, 0.0, 0.0, 1.0)], 0.0).score
