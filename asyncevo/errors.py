"""The one exception type that the CLI turns into a one-line message and a non-zero exit."""


class UserError(Exception):
    """Bad input from the user (config, file, name): the message says what is wrong and how to fix it."""


class DuplicateName(ValueError):
    """A registry name, or a config key, claimed by two owners (raised at import: a programming error
    of the second owner, never silently resolved)."""
