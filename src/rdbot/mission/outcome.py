"""What one mission input produces: messages for dashboards, records to persist, commands for the base."""

from __future__ import annotations

from dataclasses import dataclass

from rdbot.protocol import Command
from rdbot.vocab import Message, Record


@dataclass(frozen=True, slots=True)
class Outcome:
    """The effects of one input, in the order the shell must honour: persist `records`, then send.

    `error` is the refusal reason when the input was refused (the state did not change); the same
    text is also in an "error" message for the requester.
    """

    messages: tuple[Message, ...] = ()
    records: tuple[Record, ...] = ()
    base_commands: tuple[Command, ...] = ()
    error: str | None = None

    def __add__(self, other: Outcome) -> Outcome:
        """Both outcomes' effects, this one's first; errors joined by "; "."""
        errors = [e for e in (self.error, other.error) if e]
        return Outcome(
            self.messages + other.messages,
            self.records + other.records,
            self.base_commands + other.base_commands,
            "; ".join(errors) or None,
        )

    def __bool__(self) -> bool:
        return bool(self.messages or self.records or self.base_commands or self.error)


NOTHING = Outcome()
