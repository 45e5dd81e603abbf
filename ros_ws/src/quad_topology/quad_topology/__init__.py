"""Chapter 4 virtual leader and topology manager (not yet implemented; see issue 3)."""
