"""Messages are tuples underneath (decoding is cheaper) but keep the frozen dataclass contract
the rest of the host was written against: keyword construction, immutability, equality only
within a type, hash, truth, no ordering, and the dataclasses functions."""
from __future__ import annotations

import copy
import dataclasses
import pickle

import pytest
from hypothesis import given, settings, strategies as st

from mitotiani import protocol as P
from protocol_support import any_message, messages_of


@settings(max_examples=200, deadline=None)
@given(any_message)
def test_a_message_is_rebuilt_from_its_fields_by_keyword_and_by_the_dataclasses_functions(msg):
    cls = type(msg)
    by_name = {f.name: getattr(msg, f.name) for f in cls.FIELDS}
    assert cls(**by_name) == msg
    assert [f.name for f in dataclasses.fields(cls)] == [f.name for f in cls.FIELDS] == list(cls._fields)
    assert dataclasses.asdict(msg) == vars(msg) == msg.__dict__ == by_name
    assert dataclasses.replace(msg) == msg and dataclasses.is_dataclass(msg)
    assert tuple(msg) == tuple(by_name.values())  # a tuple of the fields in schema order
    assert pickle.loads(pickle.dumps(msg)) == msg and copy.deepcopy(msg) == msg
    assert hash(cls(**by_name)) == hash(msg)
    assert bool(msg)  # even a message with no fields: a dataclass instance is always true


@settings(max_examples=100, deadline=None)
@given(any_message, any_message)
def test_messages_are_equal_only_to_messages_of_their_own_type(a, b):
    if type(a) is not type(b):
        assert a != b and not a == b and b != a and not b == a
    # nor to a plain tuple of its values, from either side
    assert a != tuple(a) and tuple(a) != a and not a == tuple(a) and not tuple(a) == a
    assert (a == b) == (type(a) is type(b) and tuple(a) == tuple(b))


def test_same_values_under_another_type_are_not_equal():
    assert P.Hello(fingerprint=5) != P.Ping(token=5)
    assert P.Stop() != () and () != P.Stop()
    assert len({P.Hello(5), P.Ping(5), P.Hello(5)}) == 2


@settings(max_examples=50, deadline=None)
@given(messages_of(P.Setpoint), st.floats(-32, 32))
def test_a_message_cannot_be_changed_only_copied_with_changes(msg, value):
    before = (msg.left, msg.right)
    with pytest.raises(dataclasses.FrozenInstanceError, match="immutable"):
        msg.left = value
    with pytest.raises(dataclasses.FrozenInstanceError):
        del msg.left
    with pytest.raises(AttributeError):
        msg.extra = value  # no per-instance dict to add attributes to
    changed = dataclasses.replace(msg, left=value)
    assert (changed.left, changed.right) == (value, msg.right)
    assert (msg.left, msg.right) == before


def test_messages_have_no_order_like_dataclasses():
    with pytest.raises(TypeError):
        P.Ping(token=1) < P.Ping(token=2)  # noqa: B015
    with pytest.raises(TypeError):
        sorted([P.Pong(2, 0), P.Pong(1, 0)])


def test_keyword_construction_names_a_missing_or_unknown_field():
    with pytest.raises(TypeError, match="right"):
        P.Setpoint(left=1.0)
    with pytest.raises(TypeError, match="middle"):
        P.Setpoint(left=1.0, right=2.0, middle=0.0)


def test_repr_and_help_show_fields_with_their_schema_docs():
    assert repr(P.Setpoint(left=1.5, right=-2.0)) == "Setpoint(left=1.5, right=-2.0, mac=0)"
    for cls in P.MESSAGES:
        for spec in cls.FIELDS:
            assert getattr(cls, spec.name).__doc__.startswith(spec.doc)
        assert cls.MSG_ID in P.MESSAGE_BY_ID and P.MESSAGE_BY_NAME[cls.NAME] is cls
