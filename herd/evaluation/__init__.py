"""Evaluation on fixed seeds: the checked plan herd.evaluate runs, episodes, summaries, tables, videos."""
