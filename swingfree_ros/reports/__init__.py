"""Reports built from the library: figures and tables (matplotlib, Agg backend)."""
