"""Star catalogues the host reads (Hipparcos 2 from PyPI)."""
