import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import pytest


@pytest.fixture(scope="session")
def packing_cache_dir(tmp_path_factory):
    """One random-packing cache for the session: a packing is built once and reused."""
    return tmp_path_factory.mktemp("packings")
