"""The one base class of bad input. Every error that means "the input is
wrong" (a grasp, scenario, spec or hand file, a flag's value, an unwritable
--out, a cluster address) subclasses `InputError`; the CLI answers it with
one line 'error: ...' and exit status 2 (`rolldrake.cli.errors`)."""


class InputError(ValueError):
    """An input is invalid; the message is one line: 'FILE: FIELD: problem'."""
