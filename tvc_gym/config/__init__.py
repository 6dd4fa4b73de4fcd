"""Configuration: schemas, YAML reading with provenance, and packing into physics records."""
