"""Exports: read-only consumers of a dataset that write other formats."""
