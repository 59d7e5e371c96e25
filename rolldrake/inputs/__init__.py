"""Reading input files: the safe YAML loader every command uses (`safe_yaml`),
the one typed loader of files or in-memory data (`typed`), the limits table
that is the only source of ranges (`limits`), the base class of bad input
(`errors.InputError`), and where the shipped models are (`paths`,
`package://rolldrake/` URLs).

The bottom layer: imports nothing else of rolldrake."""
