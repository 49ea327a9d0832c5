"""Reports from saved results: figures (matplotlib, Agg) and a Markdown page (``report.report``)."""
