"""The base class of every bad-input error (a file, key, value or sample): exit status 2."""


class InputError(ValueError):
    """Input that cannot be used; the message names the file and the key, line or sample."""
