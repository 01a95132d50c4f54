"""The errors a user sees, on the bottom floor: every layer may raise them."""


class CaseError(ValueError):
    """A case that cannot run, with a message that names the key and the fix."""
