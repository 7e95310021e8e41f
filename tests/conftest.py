import pytest


@pytest.fixture(scope="session")
def packing_cache_dir(tmp_path_factory):
    """One random-packing cache for the session: a packing is built once and reused."""
    return tmp_path_factory.mktemp("packings")
