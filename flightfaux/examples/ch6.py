"""Chapter 6's examples."""
