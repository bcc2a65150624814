"""The results layer: metrics, figures, reports and summaries of runs."""
