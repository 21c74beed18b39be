"""The viser web tool: review drives, probe the model, fix alignments (reads every stage)."""
