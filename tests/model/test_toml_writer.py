"""The scenario's TOML is written by tomli-w (toml_io._toml_text): names with quotes,
backslashes, control characters and unicode, an optional inline table and per-rope tables read
back (by tomllib, an independent parser) as the same scenario."""
import tomllib

import pytest

from exuhoist import Scenario
from exuhoist.model.scenario import _toml_string

NAMES = ['shaft "No. 3"', "C:\\hoists\\koepe", 'both \\" and "\\', "Förderturm Zollern ä ß",
         "竖井 – 摩擦提升机 🚧", "'single'"]
#: control characters: no scenario name (a one-line label), but any string the writer escapes
CONTROL = "tab\there, newline\nthere, bell \x07, DEL \x7f, NUL \x00"


@pytest.mark.parametrize("name", NAMES)
def test_names_round_trip(name):
    sc = Scenario.paper().with_updates({"name": name})
    text = sc.to_toml()
    assert tomllib.loads(text)["name"] == name
    assert Scenario.from_dict(tomllib.loads(text)) == sc
    assert tomllib.loads(f"x = {_toml_string(name)}")["x"] == name


def test_control_characters_are_escaped():
    text = _toml_string(CONTROL)
    assert "\n" not in text and "\x07" not in text and tomllib.loads(f"x = {text}")["x"] == CONTROL


def test_optional_and_per_rope_tables_round_trip():
    sc = Scenario.paper().with_updates({
        "trip.emergency_stop": {"time": 30.0, "deceleration": 2.5},
        "balance_rope.count": 2,
        "balance_rope.ropes": [{"length_offset": 0.5, "lay": -1}, {"mu": 0.05}]})
    back = Scenario.from_dict(tomllib.loads(sc.to_toml()))
    assert back == sc
    assert back.trip.emergency_stop.time == 30.0 and back.balance_rope.ropes[0].lay == -1
    assert Scenario.from_dict(tomllib.loads(Scenario.paper().to_toml())) == Scenario.paper()
