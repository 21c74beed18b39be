"""Evaluation: the paper's metrics (IOU, cover_rate, dyaw, trajectory NLL) and tables I-III.

``metrics`` is importable on its own (it needs only the session calibration); ``run`` and
``report`` pull in every stage above (route, labels, model, costmap).
"""
