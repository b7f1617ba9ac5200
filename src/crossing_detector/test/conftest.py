"""Keep this package's tests on this machine and on a DDS domain of their own (docs/design.md, Isolation)."""
import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(30 + os.getpid() % 20)

import pytest


@pytest.fixture(scope='session')
def postgres():
    """A real PostgreSQL server for this test session (Debian's package, installed if missing)."""
    from crossing_detector.pg_local import LocalPostgres
    with LocalPostgres() as pg:
        yield pg


@pytest.fixture
def pg_url(postgres, request):
    """A fresh database on the session's server."""
    import re
    name = 't_' + re.sub(r'\W', '_', request.node.name.lower())[:40] + f'_{id(request) % 100000}'
    return postgres.create_database(name)
