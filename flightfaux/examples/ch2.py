"""Chapter 2's examples."""
