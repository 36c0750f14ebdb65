"""The one exception type that the CLI turns into a one-line message and a non-zero exit."""


class UserError(Exception):
    """Bad input from the user (config, file, name): the message says what is wrong and how to fix it."""


class DuplicateName(ValueError):
    """A registry name, or a config key, claimed by two owners (raised at import: a programming error
    of the second owner, never silently resolved)."""


def bom_note(text: str) -> str:
    """The hint for a TOML text that failed to parse because it starts with a byte-order mark (U+FEFF;
    some editors add one unseen, TOML has none): ``"; it starts with ..."``, or ``""`` if it does not."""
    return "; it starts with a byte-order mark (U+FEFF): save it as UTF-8 without a BOM" if text.startswith("\ufeff") else ""
