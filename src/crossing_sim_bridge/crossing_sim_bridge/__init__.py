"""Reduced FE vehicle-track model of a wheel passing a crossing and the bridge node replaying synthesized ABA."""
__version__ = '0.1.0'
