"""Keep this package's tests on this machine and on a DDS domain of their own (DESIGN.md, Isolation)."""
import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(90 + os.getpid() % 10)
