"""sleeper."""
