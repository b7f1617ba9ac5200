"""The coach's operator view: one coach status (aggregator), the live status page, the run bundle."""
__version__ = '0.1.0'
