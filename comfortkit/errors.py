"""The one error type the CLI turns into a single plain sentence and a non-zero exit."""


class UserError(Exception):
    """Bad input or settings: the message is one sentence saying what is wrong and what to do."""
