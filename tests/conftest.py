import logging

import pytest


@pytest.fixture(autouse=True, scope="session")
def _quiet_drake():
    logging.getLogger("drake").setLevel(logging.ERROR)
