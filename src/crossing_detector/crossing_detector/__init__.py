"""Localizer and SAWP crossing-degradation detector (thesis 5.2.1, 5.3.3) with offline tools."""
__version__ = '0.1.0'
SOFTWARE_VERSION = f'crossing_detector {__version__}'   # stored with every assessment
