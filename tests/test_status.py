"""The status schema (``lagr/wire/status.py``): typed values out and back, undeclared fields and wrong types refused
when a host writes them, malformed samples refused in one line when a reader reads them."""

from __future__ import annotations

import pytest

from lagr.wire import messages, status


def _array(*entries: tuple[str, list[tuple[str, str]]]):
    kv = messages.msg_class("diagnostic_msgs/msg/KeyValue")
    return messages.default(status.ARRAY, status=[
        messages.default("diagnostic_msgs/msg/DiagnosticStatus", name=name,
                         values=[kv(key=k, value=v) for k, v in pairs])
        for name, pairs in entries])


def test_typed_values_go_out_as_text_and_come_back_typed():
    fields = {"at_goal": True, "blind": False, "goal_x": 16.0, "goal_y": -0.5, "chosen_deg": None, "replans": 12,
              "mode": "feedback", "time_s": 3.25, "clock_offset_settled": True}
    text = status.encode_fields("planner", fields)
    assert ("at_goal", "true") in text and ("blind", "false") in text and ("goal_x", "16.00") in text
    assert "chosen_deg" not in dict(text), "a value not known is left out"
    counters = status.encode_counters({"in": 5, "malformed": 0})
    got = status.from_message(messages.decode(messages.encode(_array(("planner", text),
                                                                     ("planner/counters", counters))),
                                              status.ARRAY))
    assert got.host == "planner"
    assert got.fields == {k: v for k, v in fields.items() if v is not None}
    assert got.counters == {"in": 5, "malformed": 0}
    assert got.values()["at_goal"] is True and got.values()["in"] == 5


def test_an_eye_s_fields_are_read_by_its_role():
    got = status.decode([("eye/left", [("mapping", "false"), ("pairs_processed", "40")])])
    assert got.fields == {"mapping": False, "pairs_processed": 40}


@pytest.mark.parametrize(("values", "message"), [
    ({"goal": "16,0"}, "'goal' of planner is not declared"),
    ({"at_goal": "True"}, "at_goal: 'True' is not a bool"),
    ({"replans": 1.5}, "replans: 1.5 is not an int"),
    ({"replans": True}, "replans: True is not an int"),
    ({"mode": 3}, "mode: 3 is not a str"),
])
def test_a_host_cannot_write_an_undeclared_field_or_a_wrong_type(values, message):
    with pytest.raises(status.StatusError, match=message):
        status.encode_fields("planner", values)


@pytest.mark.parametrize(("entries", "message"), [
    ([("planner", [("at_goal", "yes")])], "at_goal: 'yes' is not a valid bool"),
    ([("planner", [("replans", "12.0")])], "replans: '12.0' is not a valid int"),
    ([("planner", []), ("planner/counters", [("in", "x")])], "counter in: 'x' is not an int"),
    ([("planner", []), ("eye/left", [])], "names 2 hosts"),
    ([("planner", []), ("eye/left/counters", [])], "holds an entry for eye/left/counters"),
    ([], "names 0 hosts"),
])
def test_a_malformed_status_is_refused_in_one_line(entries, message):
    with pytest.raises(status.StatusError, match=message) as refused:
        status.decode(entries)
    assert "\n" not in str(refused.value)


def test_a_newer_host_s_field_is_kept_as_text():
    assert status.decode([("planner", [("something_new", "42")])]).fields == {"something_new": "42"}


def test_every_shipped_host_s_fields_have_a_kind_and_a_name_of_their_own():
    for role, fields in status.ROLE_FIELDS.items():
        assert not set(fields) & set(status.FIELDS), f"{role} redeclares a field every host has"
        assert all(f.kind in (bool, int, float, str) for f in fields.values())
