"""The ES configuration: its budget in environment steps, its checks, its dictionary form and
that every hyperparameter enters the configuration hash."""

from __future__ import annotations

import dataclasses
import doctest

import pytest

import empirics.es.config as es_config
from empirics.es.config import LEARNER, ESConfig, es_spec
from empirics.experiments.ledger import config_hash

TOY = dict(arena="toy", arena_overrides=(("horizon", 4),), hidden=(8,), eval_episodes=8)


def test_doctests():
    """The module's doctests pass."""
    assert doctest.testmod(es_config, raise_on_error=True).attempted > 0


def test_a_generation_costs_population_times_episodes_times_horizon_plus_one_steps():
    """On the toy arena at horizon 4, 6 members x 3 episodes cost 6 * 3 * 5 = 90 steps per
    generation; 1,000 steps buy 11 generations (990 steps charged)."""
    cfg = ESConfig(population=6, episodes=3, total_steps=1000, **TOY)
    assert cfg.horizon == 4
    assert cfg.steps_per_generation == 90 and cfg.steps_per_update == 90
    assert cfg.generations == 11 and cfg.num_updates == 11
    assert cfg.steps_trained == 990
    assert cfg.num_envs == 18


@pytest.mark.parametrize(
    "field, value, words",
    [
        ("population", 7, "even"),
        ("population", 0, ">= 1"),
        ("episodes", 0, ">= 1"),
        ("total_steps", 0, ">= 1"),
        ("sigma", 0.0, "sigma"),
        ("lr", -1.0, "lr"),
        ("weight_decay", -0.1, "weight_decay"),
        ("hidden", (), "hidden"),
    ],
)
def test_bad_settings_are_refused_by_name(field, value, words):
    """Each invalid setting raises a ValueError naming what is wrong."""
    with pytest.raises(ValueError, match=words):
        ESConfig(**{**TOY, field: value})


def test_a_budget_below_one_generation_is_refused():
    """89 steps cannot pay for one 90-step generation: check_budget says so."""
    with pytest.raises(ValueError, match="less than one generation"):
        ESConfig(population=6, episodes=3, total_steps=89, **TOY).check_budget()


def test_dict_round_trip_names_the_learner():
    """to_dict carries learner 'es' and the algorithm; from_dict inverts it."""
    cfg = ESConfig(population=10, sigma=0.05, channel_overrides=(("beta", 0.5),), **TOY)
    d = cfg.to_dict()
    assert d["learner"] == LEARNER == "es" and d["algorithm"] == "open_es"
    assert ESConfig.from_dict(d) == cfg


@pytest.mark.parametrize(
    "field, value",
    [("population", 64), ("episodes", 2), ("sigma", 0.1), ("lr", 0.02), ("weight_decay", 0.0)],
)
def test_every_hyperparameter_changes_the_configuration_hash(field, value):
    """Changing one ES hyperparameter changes the hash a session records."""
    base = ESConfig(**TOY)
    other = dataclasses.replace(base, **{field: value})
    assert config_hash({"train": base.to_dict(), "warm_start": ""}) != config_hash(
        {"train": other.to_dict(), "warm_start": ""}
    )


def test_es_records_are_filed_under_their_own_spec():
    """An ES run under spec S records under es_S, a key no PPO record of S has."""
    assert es_spec("main") == "es_main" and es_spec("test") != "test"
