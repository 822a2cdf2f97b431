"""Builders, the engine that runs step chunks, and the box-test protocols."""
