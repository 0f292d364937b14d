"""Fixtures shared by the test modules."""

import pytest


@pytest.fixture
def one_thread():
    """Torch on one thread: on the shared 2-core machine OpenMP oversubscription makes training several times
    slower. Use with ``pytestmark = pytest.mark.usefixtures("one_thread")``."""
    torch = pytest.importorskip("torch")
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
