"""The one exception type that the CLI turns into a one-line message and a non-zero exit."""


class UserError(Exception):
    """Bad input from the user (config, file, name): the message says what is wrong and how to fix it."""
