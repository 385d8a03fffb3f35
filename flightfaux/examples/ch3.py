"""Chapter 3's examples."""
