"""The shared vocabulary: request kinds as enums, and one validator per field for web and mission alike."""

from __future__ import annotations

import pytest

from rdbot import vocab
from rdbot.vocab import Actor, Request, RequestKind, Role


def test_a_known_action_given_as_text_becomes_its_enum_and_an_unknown_one_stays_text() -> None:
    nurse = Actor(Role.STAFF, "infirmier")
    assert Request("keypad", nurse).action is RequestKind.KEYPAD
    assert Request("fly", nurse).action == "fly"


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: vocab.order_id("a b", "new_order"), "new_order: `id` must be 1-40 letters"),
        (lambda: vocab.order_id(True, "new_order"), "got True"),
        (lambda: vocab.room_name("F-9", ["F-024"], "new_order"), "room 'F-9'; this site's rooms are F-024"),
        (lambda: vocab.keypad_key("E"), "field 'key' must be one of 0-9, A-D, * or #, got 'E'"),
        (lambda: vocab.role_may(Role.PATIENT, RequestKind.NEW_ORDER), "not allowed for a patient"),
    ],
)
def test_each_validator_names_the_field_and_what_it_expected(call, message) -> None:
    with pytest.raises(vocab.VocabError, match=message.replace("*", r"\*")):
        call()


def test_validators_pass_good_values_and_normalise_them() -> None:
    assert vocab.order_id(42, "x") == "42"
    assert vocab.keypad_key(7) == "7" and vocab.keypad_key("b") == "B"
    vocab.role_may(Role.PATIENT, RequestKind.KEYPAD)
    vocab.role_may(Role.SYSTEM, RequestKind.NEW_ORDER)


def test_an_error_quotes_at_most_64_characters_of_its_input() -> None:
    with pytest.raises(vocab.VocabError) as caught:
        vocab.order_id("x" * 5000, "new_order")
    message = str(caught.value)
    assert "x" * (vocab.MAX_ECHO + 1) not in message and "(5002 characters)" in message
