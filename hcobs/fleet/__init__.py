"""Many drives of one road: alignment, fusion, IRI with intervals (imports nothing here)."""
