import pytest

import mjx_infant


@pytest.fixture(scope="session")
def infant():
    """The default infant, built once per session (building compiles the model twice)."""
    return mjx_infant.build()
