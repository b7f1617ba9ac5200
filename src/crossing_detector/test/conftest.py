"""Keep this package's tests on this machine and on a DDS domain of their own (docs/design.md, Isolation)."""
import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(30 + os.getpid() % 20)

from aba_acquisition.qos import use_fastdds_profile  # noqa: E402

import pytest  # noqa: E402

use_fastdds_profile()   # the test drivers publish and subscribe like the suite's nodes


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
