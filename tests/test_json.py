"""The JSON parser of the readers: one error type, refused values named and placed."""

from __future__ import annotations

import json

import pytest

from eigenwalk import _json


def test_too_deep_a_nesting_has_no_line():
    # it was a JSONDecodeError at position 0, which reads "line 1 column 1"
    with pytest.raises(json.JSONDecodeError, match="^values nested too deeply$") as error:
        _json.loads("[" * 100_000 + "]" * 100_000)
    assert error.value.lineno is None


@pytest.mark.parametrize("text, shown", [
    ('{"a": [1, 2, 1' + "0" * 400 + "]}", r"100000000000\.\.\. \(401 characters\) at a\[2\]"),
    ('{"a": -1' + "0" * 5000 + "}", r"-10000000000\.\.\. \(5002 characters\) at a"),
    ('{"a": 1e400}', "1e400 at a"),
], ids=["int", "long int", "float"])
def test_an_integer_beyond_float_range_is_refused_as_a_float_is(text, shown):
    # an integer beyond float range was read as a Python int, and a float's reader
    # then told of it in words of its own
    with pytest.raises(json.JSONDecodeError,
                       match=f"^the number {shown} is beyond the range of a float$"):
        _json.loads(text, overflow=False)
    assert _json.loads("[1, -2, 3.5, 1" + "0" * 300 + "]", overflow=False)[:3] == [1, -2, 3.5]


def test_check_fields_tells_unknown_then_missing_fields_in_one_wording():
    from eigenwalk.errors import ParseError

    with pytest.raises(ParseError, match=r"^f.json: pose has unknown field\(s\) 'Angles': it "
                                         r"holds angles, fps; did you mean 'angles'\?$"):
        _json.check_fields({"Angles": 1}, ["angles", "fps"], "pose", "f.json",
                           required=["angles"])
    with pytest.raises(ParseError, match=r"^f.json: pose is missing field\(s\) 'angles'$"):
        _json.check_fields({"other": 1}, None, "pose", "f.json", required=["angles"])
    _json.check_fields({"angles": 1, "other": 2}, None, "pose", "f.json", required=["angles"])


def test_a_nan_token_is_refused_with_the_word_for_an_unknown_value():
    # Python's json.dump writes NaN by default: the message says what JSON has instead
    with pytest.raises(json.JSONDecodeError, match=r"^NaN is not JSON \(write null for an "
                                                   r"unknown value, where the format "
                                                   r"takes one\)$"):
        _json.loads('{"a": NaN}')
    with pytest.raises(json.JSONDecodeError, match="^Infinity is not JSON$"):
        _json.loads('{"a": Infinity}')
