"""Keep this package's tests on this machine and on a DDS domain of their own (docs/design.md, Isolation)."""
import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(50 + os.getpid() % 20)

from aba_acquisition.qos import use_fastdds_profile  # noqa: E402

use_fastdds_profile()   # the test drivers publish and subscribe like the suite's nodes
