"""sleeperstudy: DEM box tests of elastic sleepers on discrete ballast."""

__version__ = "0.1.0"
