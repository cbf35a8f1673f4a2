"""Scoring trained models and the references on the test sets, and reporting the results."""
