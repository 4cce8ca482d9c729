"""The auvmission command line (a thin click layer over the library)."""
