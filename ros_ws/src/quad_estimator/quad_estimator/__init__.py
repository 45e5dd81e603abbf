"""Chapter 4 sliding-mode estimators (not yet implemented; see issue 3)."""
