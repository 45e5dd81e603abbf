"""Chapter 4 distributed sliding-mode estimators (core and node)."""
