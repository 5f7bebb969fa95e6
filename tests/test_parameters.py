"""One source for every parameter: the configuration file reads every field of the runtime
objects from its key, and a rule between parameters is the runtime objects' own, so Python and
the file refuse the same values in the same words (the file names its keys)."""

import pytest

from activeshell.errors import ParameterError
from activeshell.io.config import (
    MATERIAL_KEYS,
    TERMS_KEYS,
    Config,
    ConfigError,
    _file_keys,
    parse_config,
)
from activeshell.model.parameters import Material, Terms, check_thin_shell
from activeshell.solver.time_settings import TimeControl


def _message(call) -> str:
    with pytest.raises(ParameterError) as info:
        call()
    return str(info.value)


def _file_message(data: dict) -> str:
    with pytest.raises(ConfigError) as info:
        parse_config(data)
    return str(info.value)


def test_a_step_longer_than_the_turnover_time_is_refused_alike_from_python_and_a_file():
    python = _message(lambda: TimeControl(dt=0.5).check_turnover(Material(depolymerization=4.0)))
    assert python == ("dt = 0.5 is too large: it exceeds the turnover time 1/k_d = 0.25 "
                      "(depolymerization = 4.0)")
    in_file = _file_message({"time": {"dt": 0.5}, "material": {"depolymerization": 4.0}})
    keyed = python.replace("dt =", "time.dt =").replace("(depolymerization",
                                                         "(material.depolymerization")
    assert f"config: {keyed}" in in_file


def test_the_turnover_rule_allows_a_step_of_exactly_the_turnover_time_and_no_turnover():
    TimeControl(dt=0.25).check_turnover(Material(depolymerization=4.0))
    TimeControl(dt=0.9).check_turnover(Material(depolymerization=0.0, polymerization=0.0))
    parse_config({"time": {"dt": 0.25}})


def test_a_thick_shell_is_refused_alike_from_python_and_a_file():
    python = _message(lambda: check_thin_shell(1.5, 1.0))
    assert python == ("thickness = 1.5 must be smaller than the radius (radius = 1.0): the "
                      "shell must be thin")
    in_file = _file_message({"material": {"initial_thickness": 1.5}})
    keyed = python.replace("thickness =", "material.initial_thickness =").replace(
        "(radius", "(geometry.radius")
    assert f"config: {keyed}" in in_file
    check_thin_shell(0.02, 1.0)


def test_material_parameters_carry_every_material_field_from_its_key():
    assert set(MATERIAL_KEYS) == set(Material.model_fields)
    data: dict = {}
    expected = {}
    for name, key in MATERIAL_KEYS.items():
        value = Material.model_fields[name].default * 2 + 0.5  # valid and not the default
        section, item = key.split(".")
        data.setdefault(section, {})[item] = value
        expected[name] = value
    assert parse_config(data).material_parameters() == Material(**expected)


@pytest.mark.parametrize("model,keys", [(Material, MATERIAL_KEYS), (Terms, TERMS_KEYS)])
def test_each_key_is_the_field_of_the_runtime_object(model, keys):
    for name, key in keys.items():
        section, item = key.split(".")
        field = Config.model_fields[section].annotation.model_fields[item]
        own = model.model_fields[name]
        assert (field.default, field.metadata, field.description) == (
            own.default, own.metadata, own.description), key


def test_terms_carry_every_option_and_the_switches():
    options = {name for name in Terms.model_fields if name not in Terms.switch_names()}
    assert set(TERMS_KEYS) == options
    cfg = parse_config({"model": {"formulation": "virtual_power", "term_set": "paper_code"},
                        "numerics": {"coupling": "symmetric", "cross_curvature_limit": 1.0,
                                     "terms_off": ["bending", "active_moment"]}})
    assert cfg.terms() == Terms(formulation="virtual_power", term_set="paper_code",
                                coupling="symmetric", cross_curvature_limit=1.0,
                                bending=False, active_moment=False)


def test_a_runtime_field_without_a_key_cannot_be_forgotten():
    class Stiffer(Material):
        stiffness: float = 1.0

    with pytest.raises(TypeError, match=r"Stiffer\.stiffness must be a key of exactly one "
                                        r"section.*none of \[material\], \[numerics\]"):
        _file_keys(Stiffer, ("material", "numerics"))
