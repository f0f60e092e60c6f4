"""Quoting a client's input in an error message: at most `MAX_ECHO` characters of it, never all of it."""

MAX_ECHO = 64


def quoted(value: object, *, bare: bool = False) -> str:
    """`value` as an error message shows it: its repr (or `str` when `bare`), cut to `MAX_ECHO` characters.

    A cut value ends with "…" and says how long it was, so a 5 MB id gets a one-line answer.
    """
    text = str(value) if bare else repr(value)
    if len(text) <= MAX_ECHO:
        return text
    return f"{text[:MAX_ECHO]}… ({len(text)} characters)"
