"""Evaluation on fixed seeds: episodes, summaries, tables, videos."""
