"""Acquisition nodes (accelerometer, NMEA GPS, tachometer) and the MCAP recorder and player of the ABA crossing
suite."""
__version__ = '0.1.0'
