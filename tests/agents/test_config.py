import json
from dataclasses import dataclass

import numpy as np
import pytest

from ggp_agents.config import Config, decode_nonfinite, option, strict_dumps


@dataclass(frozen=True)
class Demo(Config):
    pop_size: int = option(150, "candidates per generation", low=2)
    rate: float = option(0.5, "probability of a mutation", low=0.0, high=1.0)
    slope: float = option(4.9, "sigmoid slope", low=0.0, low_open=True)
    activation: str = option("tanh", "hidden activation", choices=("tanh", "relu"))
    hidden: tuple[int, ...] = option((8,), "hidden layer sizes")
    flag: bool = option(True, "a switch")


def test_defaults_are_valid_and_ints_become_floats():
    assert Demo().pop_size == 150
    assert isinstance(Demo(rate=1).rate, float)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"pop_size": 1}, r"Demo.pop_size=1.*\[2, inf\]"),
        ({"rate": 1.5}, r"Demo.rate=1.5.*\[0.0, 1.0\]"),
        ({"rate": float("nan")}, r"Demo.rate=nan"),
        ({"slope": 0.0}, r"Demo.slope=0.0.*\(0.0, inf\]"),
        ({"activation": "swish"}, r"Demo.activation='swish'.*'tanh', 'relu'"),
        ({"pop_size": 3.5}, r"Demo.pop_size=3.5.*int"),
        ({"pop_size": True}, r"Demo.pop_size=True"),
        ({"hidden": (0,)}, r"Demo.hidden"),
        ({"flag": 1}, r"Demo.flag=1.*bool"),
    ],
)
def test_out_of_range_field_names_field_value_and_range(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Demo(**kwargs)


def test_unknown_field_lists_known_fields():
    with pytest.raises(ValueError, match="unknown Demo field.*popsize.*known fields: activation"):
        Demo.from_dict({"popsize": 3})


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_save_load_round_trip(tmp_path, suffix):
    cfg = Demo(pop_size=7, rate=0.25, hidden=(3, 4), activation="relu", flag=False)
    cfg.save(tmp_path / f"c{suffix}")
    assert Demo.load(tmp_path / f"c{suffix}") == cfg


def test_partial_file_keeps_defaults(tmp_path):
    (tmp_path / "c.toml").write_text("pop_size = 20\n")
    assert Demo.load(tmp_path / "c.toml") == Demo(pop_size=20)


def test_corrupt_file_is_a_clear_error(tmp_path):
    (tmp_path / "c.json").write_text("{not json")
    with pytest.raises(ValueError, match="not a valid JSON file"):
        Demo.load(tmp_path / "c.json")
    with pytest.raises(ValueError, match="expected .toml or .json"):
        Demo().save(tmp_path / "c.yaml")


def test_coerce_takes_an_instance_a_dict_or_a_file_and_names_the_argument_otherwise(tmp_path):
    from ggp_agents.neat import NEATConfig

    cfg = NEATConfig(pop_size=30)
    assert NEATConfig.coerce(cfg, "config") is cfg
    assert NEATConfig.coerce({"pop_size": 30}, "config") == cfg
    cfg.save(tmp_path / "c.toml")
    assert NEATConfig.coerce(tmp_path / "c.toml", "config") == cfg
    with pytest.raises(ValueError, match="config for neat must be a NEATConfig, a dict or a .toml/.json path, got int"):
        NEATConfig.coerce(3, "config for neat")


@pytest.mark.parametrize(
    "data, text",
    [
        ({"a": [1, 2.5, (3, True)], "b": None, "c": "NaN-free"}, '{"a": [1, 2.5, [3, true]], "b": null, "c": "NaN-free"}'),
        ({"best": float("-inf"), "rows": [[0.5, float("nan")]], "top": (float("inf"),)},
         '{"best": "-Infinity", "rows": [[0.5, "NaN"]], "top": ["Infinity"]}'),
        ({"n": np.int64(3), "x": np.float64(0.1), "ok": np.bool_(True)}, '{"n": 3, "x": 0.1, "ok": true}'),
        ({"v": np.array([1.5, np.nan]), "f": np.float32(np.inf)}, '{"v": [1.5, "NaN"], "f": "Infinity"}'),
        ([np.float64(np.nan), 2.0], '["NaN", 2.0]'),
    ],
)
def test_strict_dumps_writes_strict_json_with_nonfinite_and_numpy_values_encoded(data, text):
    assert strict_dumps(data) == text
    assert strict_dumps(data, sort_keys=True, indent=1) == json.dumps(json.loads(text), sort_keys=True, indent=1)
    back = decode_nonfinite(json.loads(strict_dumps(data)))
    assert json.dumps(back) == json.dumps(decode_nonfinite(json.loads(text)))
