"""Keep the system tests on this machine and on a DDS domain of their own (DESIGN.md, Isolation)."""
import os
from pathlib import Path

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(70 + os.getpid() % 20)

from aba_acquisition.qos import use_fastdds_profile  # noqa: E402

use_fastdds_profile()   # the test drivers publish and subscribe like the suite's nodes


@pytest.fixture()
def register(tmp_path: Path) -> Path:
    """A one-crossing register, enough for a localizer_node to start."""
    path = tmp_path / 'crossings.csv'
    path.write_text('id,type,lat,lon,heading_deg,nose_side,track\nX1,54E1-1:9,52.1,5.1,45.0,left,1\n')
    return path
