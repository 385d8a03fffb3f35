"""Chapter 4's examples."""
