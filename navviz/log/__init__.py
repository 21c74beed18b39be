"""Rerun logging of drives, evaluations and web-tool sessions (reads every stage; nothing imports it)."""
