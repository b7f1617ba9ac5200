"""Keep this package's tests on this machine and on a DDS domain of their own (DESIGN.md, Isolation)."""
import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(90 + os.getpid() % 10)

# the acquisition tests' process helpers (start a node executable, collect messages): one copy
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / 'aba_acquisition' / 'test'))
# ... and the detector tests' synthetic passage windows
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / 'crossing_detector' / 'test'))
