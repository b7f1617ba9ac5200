"""Keep this package's tests on this machine and on a DDS domain of their own (docs/design.md, Isolation)."""
import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(10 + os.getpid() % 20)
