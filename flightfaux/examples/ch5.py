"""Chapter 5's examples."""
